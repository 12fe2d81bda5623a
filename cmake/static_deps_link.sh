#!/usr/bin/env bash
# Link launcher of the eocal command (apps/CMakeLists.txt, EOCAL_STATIC_CLI_DEPS): runs the link
# command it is given with each of the listed system shared libraries replaced by its static
# archive beside it, and the C++ and Fortran runtimes static. Loading some twenty shared libraries
# (Ceres' SuiteSparse, LAPACK and BLAS, glog, gflags, GeographicLib) costs a process about 8 ms of
# CPU; a static command starts in about 2 ms, which is most of a small calibration's time.
# The command is linked at a fixed address (-no-pie): the loader then has no relocations to apply
# to its 57 KB of vtables and tables (6,000 fewer relocations, 15 fewer page faults a process).
#
# Three attempts, the first that links and runs (`eocal --version`) is kept:
# 1. Fully static (-static, C library included): no dynamic loader at all. The shared libraries
#    that remain in 2 (the C and maths libraries, libunwind, liblzma, METIS) cost a process about
#    1.5 ms of CPU and 60 page faults more (measured when this link was the default; CHANGELOG.md).
#    Debian has no static METIS; CHOLMOD refers to two of its functions for its nested-dissection
#    ordering, which eocal never asks for (its solves are dense: DENSE_QR). When libmetis.a is
#    missing, cmake/metis_unavailable.c stands in for them: each returns METIS_ERROR, which
#    CHOLMOD reports as a failed ordering. The POSIX thread functions the runtimes (libstdc++,
#    libgfortran, libgomp) refer to weakly are pulled in explicitly (-u): a weak reference does
#    not take a member out of libc.a, and a call through it would jump to address 0.
# 2. The system libraries static, the C library, libm, libunwind and METIS shared.
# 3. The original command unchanged (an archive is missing or the static links fail).
set -u
cxx=$1
libs="glog gflags spqr cholmod amd camd ccolamd colamd suitesparseconfig cxsparse lapack blas f77blas atlas GeographicLib"
args=()
replaced=0
out=""
previous=""
for a in "$@"; do
  [[ $previous == "-o" ]] && out=$a
  previous=$a
  if [[ $a =~ ^(.*)/lib([A-Za-z0-9_]+)\.so(\.[0-9.]+)?$ ]] && [[ " $libs " == *" ${BASH_REMATCH[2]} "* ]] &&
    [[ -f "${BASH_REMATCH[1]}/lib${BASH_REMATCH[2]}.a" ]]; then
    args+=("${BASH_REMATCH[1]}/lib${BASH_REMATCH[2]}.a")
    replaced=1
    continue
  fi
  args+=("$a")
done
[[ $replaced == 1 && -n $out ]] || exec "$@"
# What the archives need that their shared forms brought in themselves.
extra=()
for f in libgfortran.a libquadmath.a libgomp.a; do
  p=$("$cxx" -print-file-name="$f")
  [[ $p == /* ]] || exec "$@"
  extra+=("$p")
done

runs() { "$out" --version >/dev/null 2>&1; }

# 1. Fully static: METIS from its archive or the stand-ins.
workdir=$(mktemp -d) || exec "$@"
trap 'rm -rf "$workdir"' EXIT
metis_static=$("$cxx" -print-file-name=libmetis.a)
if [[ $metis_static != /* ]]; then
  metis_static="$workdir/metis_unavailable.o"
  "$cxx" -x c -O2 -c "$(dirname "$0")/metis_unavailable.c" -o "$metis_static" 2>/dev/null ||
    metis_static=""
fi
gcc_eh=$("$cxx" -print-file-name=libgcc_eh.a)
if [[ -n $metis_static && $gcc_eh == /* ]]; then
  static=("$metis_static")
  for s in pthread_once pthread_getspecific pthread_setspecific pthread_create pthread_join \
    pthread_equal pthread_self pthread_detach pthread_cancel sched_yield pthread_mutex_lock \
    pthread_mutex_trylock pthread_mutex_timedlock pthread_mutex_unlock pthread_mutex_init \
    pthread_mutex_destroy pthread_cond_init pthread_cond_broadcast pthread_cond_signal \
    pthread_cond_wait pthread_cond_timedwait pthread_cond_destroy pthread_key_create \
    pthread_key_delete pthread_mutexattr_init pthread_mutexattr_settype \
    pthread_mutexattr_destroy; do
    static+=("-Wl,-u,$s")
  done
  # libgcc_eh before libunwind: the C++ runtime's _Unwind_* from libgcc_eh, glog's unw_* from
  # libunwind (whose archive defines _Unwind_* too).
  static+=(-static "$gcc_eh" -lunwind -llzma -lpthread -no-pie)
  if "${args[@]}" "${extra[@]}" "${static[@]}" 2>/dev/null && runs; then
    exit 0
  fi
fi

# 2. The system libraries static, the C library and METIS shared.
metis=$("$cxx" -print-file-name=libmetis.so.5)
[[ $metis == /* ]] && extra+=("$metis")
if "${args[@]}" "${extra[@]}" -lunwind -lpthread -static-libstdc++ -static-libgcc -no-pie \
  2>/dev/null && runs; then
  exit 0
fi
rm -rf "$workdir"
exec "$@"
