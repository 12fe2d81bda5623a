// Internal: a fixed-size array for millions of elements, backed by an anonymous mapping with
// transparent huge pages requested (madvise), so that touching it costs few page faults.
// Elements are constructed by the caller (Emplace) in parallel; T must be trivially destructible.
#ifndef EOCAL_SRC_LARGE_ARRAY_H_
#define EOCAL_SRC_LARGE_ARRAY_H_

#include <sys/mman.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <new>
#include <type_traits>

namespace eocal {
namespace internal {

// Asks for transparent huge pages on the whole 2 MiB pages inside [data, data + bytes) (memory
// not yet touched, e.g. just reserved by a std::vector): fewer page faults when it is filled.
inline void AdviseHugePages(const void* data, size_t bytes) {
  constexpr uintptr_t kHuge = uintptr_t{1} << 21;
  if (bytes < 2 * kHuge) return;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

template <typename T>
class LargeArray {
  static_assert(std::is_trivially_destructible<T>::value,
                "LargeArray holds trivially destructible types");

 public:
  explicit LargeArray(size_t n) : size_(n) {
    bytes_ = std::max<size_t>(n * sizeof(T), 1);
    if (bytes_ >= (size_t{1} << 21)) {
      void* p = mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (p != MAP_FAILED) {
        madvise(p, bytes_, MADV_HUGEPAGE);
        data_ = static_cast<T*>(p);
        mapped_ = true;
        return;
      }
    }
    data_ = static_cast<T*>(::operator new(bytes_));
  }
  ~LargeArray() {
    if (mapped_) {
      munmap(data_, bytes_);
    } else {
      ::operator delete(data_);
    }
  }
  LargeArray(const LargeArray&) = delete;
  LargeArray& operator=(const LargeArray&) = delete;

  // Constructs element i (placement new); every element must be constructed before it is read.
  void Emplace(size_t i, const T& value) { new (data_ + i) T(value); }
  const T& operator[](size_t i) const { return data_[i]; }
  size_t size() const { return size_; }
  // Raw storage, e.g. to sort constructed elements in place.
  T* data() { return data_; }
  const T* begin() const { return data_; }
  const T* end() const { return data_ + size_; }

 private:
  T* data_ = nullptr;
  size_t size_ = 0;
  size_t bytes_ = 0;
  bool mapped_ = false;
};

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_LARGE_ARRAY_H_
