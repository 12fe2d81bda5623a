// The ids (user labels) of a set's observations, in one buffer: no string per id, each id a view
// of the buffer (ObservationSet::ids; the CSV reader appends to it as it parses).
#ifndef EOCAL_ID_LIST_H_
#define EOCAL_ID_LIST_H_

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace eocal {

class IdList {
 public:
  IdList() = default;
  // A copy's buffers are reserved at their size first (large lists on huge pages: a copy of a
  // million ids then takes a few page faults, not thousands).
  IdList(const IdList& other);
  IdList& operator=(const IdList& other);
  IdList(IdList&&) noexcept = default;
  IdList& operator=(IdList&&) noexcept = default;

  // The number of ids (some may be empty).
  size_t size() const { return ends_.size(); }
  bool empty() const { return ends_.empty(); }
  // Id i, valid until the list changes. i < size().
  std::string_view operator[](size_t i) const {
    const size_t begin = i == 0 ? 0 : ends_[i - 1];
    return std::string_view(text_).substr(begin, ends_[i] - begin);
  }
  // True when no id has a character (every id empty, or none).
  bool AllEmpty() const { return text_.empty(); }

  void push_back(std::string_view id) {
    text_.append(id);
    ends_.push_back(text_.size());
  }
  // Makes room for `ids` more ids of `text_bytes` more characters in all: push_back() then does
  // not reallocate (a reader that knows an upper bound, e.g. its lines and bytes, says so; the
  // room untouched costs address space only).
  void Reserve(size_t ids, size_t text_bytes);
  // Appends every id of `other`, in order.
  void Append(const IdList& other);
  // Keeps the first n ids, or adds empty ones up to n.
  void Resize(size_t n);
  // Replaces id i (i < size()). Moves every later id: O(characters after it); build a list with
  // push_back().
  void Set(size_t i, std::string_view id);
  void clear() {
    text_.clear();
    ends_.clear();
  }

  bool operator==(const IdList& o) const { return text_ == o.text_ && ends_ == o.ends_; }
  bool operator!=(const IdList& o) const { return !(*this == o); }

 private:
  std::string text_;          // the ids, one after another
  std::vector<size_t> ends_;  // where each id ends in text_
};

}  // namespace eocal

#endif  // EOCAL_ID_LIST_H_
