// Atomic output files: written to a temporary file in the same directory, flushed, then renamed
// over the target, so a failed or interrupted run never leaves a partial file.
#ifndef EOCAL_ATOMIC_FILE_H_
#define EOCAL_ATOMIC_FILE_H_

#include <string>
#include <string_view>

namespace eocal {

// Writes `contents` to `path` atomically. Throws eocal::Error (naming the path and the system's
// reason) when the directory is not writable or the disk is full; `path` is then untouched.
void WriteFileAtomically(const std::string& path, std::string_view contents);

}  // namespace eocal

#endif  // EOCAL_ATOMIC_FILE_H_
