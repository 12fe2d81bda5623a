#include "eocal/id_list.h"

#include <glog/logging.h>

#include <algorithm>

#include "base/large_array.h"

namespace eocal {

void IdList::Reserve(size_t ids, size_t text_bytes) {
  text_.reserve(text_.size() + text_bytes);
  ends_.reserve(ends_.size() + ids);
  // Large lists: huge pages for the room, fewer page faults as it fills.
  internal::AdviseHugePages(text_.data() + text_.size(), text_bytes);
  internal::AdviseHugePages(ends_.data() + ends_.size(), ids * sizeof(size_t));
}

IdList::IdList(const IdList& other) { Append(other); }

IdList& IdList::operator=(const IdList& other) {
  if (this != &other) {
    IdList copy(other);
    *this = std::move(copy);
  }
  return *this;
}

void IdList::Append(const IdList& other) {
  const size_t shift = text_.size();
  // At least doubling when it grows: appending many lists stays linear.
  if (ends_.capacity() < size() + other.size() || text_.capacity() < shift + other.text_.size())
    Reserve(std::max(other.size(), size()), std::max(other.text_.size(), shift));
  text_.append(other.text_);
  for (size_t end : other.ends_) ends_.push_back(shift + end);
}

void IdList::Resize(size_t n) {
  if (n < ends_.size()) {
    text_.resize(n == 0 ? 0 : ends_[n - 1]);
    ends_.resize(n);
  } else {
    ends_.resize(n, text_.size());
  }
}

void IdList::Set(size_t i, std::string_view id) {
  CHECK_LT(i, ends_.size());
  const size_t begin = i == 0 ? 0 : ends_[i - 1];
  const size_t old_length = ends_[i] - begin;
  text_.replace(begin, old_length, id);
  for (size_t k = i; k < ends_.size(); ++k) ends_[k] = ends_[k] - old_length + id.size();
}

}  // namespace eocal
