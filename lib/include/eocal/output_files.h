// The outputs of one command, written together and never over an input (docs/formats.md,
// "Outputs"):
//   * AddInput()/AddOutput() then Check(), before any work: an output that names an input (the
//     same path, or the same file through a symlink or a hard link: device and inode) or another
//     output is an error naming both flags; so is an output whose directory is missing or not
//     writable, or that is a directory.
//   * Stage(): a regular file (or a new path) is written to a temporary file beside its target;
//     a symlink is followed and its target replaced; a character device, a FIFO, "/dev/stdout" or
//     "-" (standard output) is kept to be written directly.
//   * Commit(): renames every temporary into place once all are written, then writes the direct
//     outputs; any failure (a full disk, a failed write to standard output) is an error.
//   * Temporaries never outlive an OutputFiles: its destructor removes them. The library installs
//     no signal handler: a program that wants them removed on a signal too calls
//     RemoveTemporaryOutputs() from its own handler (the eocal command does, on SIGINT, SIGTERM
//     and SIGHUP).
#ifndef EOCAL_OUTPUT_FILES_H_
#define EOCAL_OUTPUT_FILES_H_

#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace eocal {

class OutputFiles {
 public:
  OutputFiles() = default;
  OutputFiles(const OutputFiles&) = delete;
  OutputFiles& operator=(const OutputFiles&) = delete;
  ~OutputFiles();

  // `flag` names the path in messages ("--observations"); an empty path is ignored.
  void AddInput(const std::string& flag, const std::string& path);
  void AddOutput(const std::string& flag, const std::string& path);
  // Throws eocal::Error for the first collision or unwritable output (see above).
  void Check() const;
  // Writes the contents of output `flag` to its temporary file (or keeps them for a direct
  // output). Throws eocal::Error naming the path on failure (the target is untouched).
  void Stage(const std::string& flag, std::string_view contents);
  // The same with the contents produced in pieces: produce(write) calls write(piece) in order, each
  // piece going straight to the temporary file (nothing of the whole is held in memory).
  using Writer = std::function<void(std::string_view)>;
  void StageStream(const std::string& flag, const std::function<void(const Writer&)>& produce);
  // Puts every staged output in place.
  void Commit();
  // True when an output is standard output ("-" or "/dev/stdout"): a command then keeps its own
  // messages off it (the CLI prints them on standard error), so that it carries only the file.
  bool WritesToStandardOutput() const;
  // The path given for output `flag` ("" when none).
  const std::string& PathOf(const std::string& flag) const;
  // Flush each temporary to the disk (fsync) before it is renamed into place (default). A caller
  // writing many files may turn it off and flush them all at once (SyncFileSystemOf()).
  void set_sync(bool sync) { sync_ = sync; }

 private:
  struct Entry {
    std::string flag, path;
    std::string target;     // the file replaced (a symlink's target), for regular outputs
    std::string temporary;  // the staged temporary file, when staged
    std::string direct;     // staged contents of a direct (non-regular) output
    bool is_direct = false, staged = false;
  };
  Entry* Find(const std::string& flag);
  std::vector<Entry> inputs_, outputs_;
  bool sync_ = true;
};

// Removes every temporary file that an OutputFiles of this process has staged and not yet put in
// place or removed. Async-signal-safe (unlink only, no allocation, no lock): for a program's own
// signal handler, which then ends the process. The library never installs one itself.
void RemoveTemporaryOutputs();

// Called with the path of each temporary file once it is complete, before it is put in place
// (null: none, the default). A program's fault injection (the eocal command's tests raise a
// signal there); it must not throw.
using StagedOutputObserver = void (*)(const std::string& temporary_path);
void SetStagedOutputObserver(StagedOutputObserver observer);

// Flushes every written file of the file system that holds `path` to the disk (syncfs); throws
// eocal::Error naming the path when it fails.
void SyncFileSystemOf(const std::string& path);

// Writes `contents` to `path` as the only output of a command (OutputFiles with one entry).
// Throws eocal::Error (naming the path and the system's reason) when the directory is not
// writable or the disk is full; `path` is then untouched.
void WriteFileAtomically(const std::string& path, std::string_view contents);

}  // namespace eocal

#endif  // EOCAL_OUTPUT_FILES_H_
