// Atomic output files (kept for compatibility): WriteFileAtomically() is declared in
// output_files.h, with the OutputFiles class that writes a command's outputs together.
#ifndef EOCAL_ATOMIC_FILE_H_
#define EOCAL_ATOMIC_FILE_H_

#include "eocal/output_files.h"

#endif  // EOCAL_ATOMIC_FILE_H_
