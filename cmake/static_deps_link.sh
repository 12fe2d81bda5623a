#!/usr/bin/env bash
# Link launcher of the eocal command (apps/CMakeLists.txt, EOCAL_STATIC_CLI_DEPS): runs the link
# command it is given with each of the listed system shared libraries replaced by its static
# archive beside it, and the C++ and Fortran runtimes static. Loading some twenty shared libraries
# (Ceres' SuiteSparse, LAPACK and BLAS, glog, gflags, GeographicLib) costs a process about 8 ms of
# CPU; a static command starts in about 2 ms, which is most of a small calibration's time.
# The command is linked at a fixed address (-no-pie): the loader then has no relocations to apply
# to its 57 KB of vtables and tables (6,000 fewer relocations, 15 fewer page faults a process).
# When any archive is missing or the static link fails, the original command is run unchanged.
set -u
cxx=$1
libs="glog gflags spqr cholmod amd camd ccolamd colamd suitesparseconfig cxsparse lapack blas f77blas atlas GeographicLib"
args=()
replaced=0
for a in "$@"; do
  if [[ $a =~ ^(.*)/lib([A-Za-z0-9_]+)\.so(\.[0-9.]+)?$ ]] && [[ " $libs " == *" ${BASH_REMATCH[2]} "* ]] &&
    [[ -f "${BASH_REMATCH[1]}/lib${BASH_REMATCH[2]}.a" ]]; then
    args+=("${BASH_REMATCH[1]}/lib${BASH_REMATCH[2]}.a")
    replaced=1
    continue
  fi
  args+=("$a")
done
# What the archives need that their shared forms brought in themselves.
extra=()
for f in libgfortran.a libquadmath.a libgomp.a; do
  p=$("$cxx" -print-file-name="$f")
  if [[ $p != /* ]]; then exec "$@"; fi
  extra+=("$p")
done
metis=$("$cxx" -print-file-name=libmetis.so.5)
[[ $metis == /* ]] && extra+=("$metis")
if [[ $replaced == 1 ]] &&
  "${args[@]}" "${extra[@]}" -lunwind -lpthread -static-libstdc++ -static-libgcc -no-pie 2>/dev/null; then
  exit 0
fi
exec "$@"
