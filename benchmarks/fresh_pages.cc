// What a fresh page costs on this machine: maps N MiB, touches every 4 KiB page, unmaps; four
// times in a row, with transparent huge pages requested and refused (MADV_HUGEPAGE,
// MADV_NOHUGEPAGE). The first time of each kind is memory this process has not had (on a VM the
// host backs it then); the later ones reuse what the kernel just got back. Prints ms per MiB.
//   eocal_fresh_pages [MiB]   (default 64)
#include <sys/mman.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <initializer_list>

namespace {

double TouchMs(size_t bytes, bool huge) {
  const auto start = std::chrono::steady_clock::now();
  void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) return -1.0;
  madvise(p, bytes, huge ? MADV_HUGEPAGE : MADV_NOHUGEPAGE);
  for (size_t i = 0; i < bytes; i += 4096) static_cast<volatile char*>(p)[i] = 1;
  const auto end = std::chrono::steady_clock::now();
  munmap(p, bytes);
  return std::chrono::duration<double, std::milli>(end - start).count();
}

}  // namespace

int main(int argc, char** argv) {
  const size_t mib = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 64;
  if (mib == 0) return 2;
  for (bool huge : {false, true}) {
    std::printf("%-11s", huge ? "huge pages" : "4 KiB pages");
    for (int k = 0; k < 4; ++k) std::printf(" %7.3f", TouchMs(mib << 20, huge) / mib);
    std::printf("  ms per MiB (%zu MiB, four times)\n", mib);
  }
  return 0;
}
