// Internal: the solver's observations (PointingObservation, pointing_residual.h), n of them, read
// by index. Two layouts behind one interface:
//   owned: every field stored (88 bytes an observation), filled with Emplace(); for samples,
//     tests and benchmarks;
//   a view of a set's observations (View()): only what the solver derives is stored (the
//     gimbal trigonometry, 32 bytes, and the whitening, 32 bytes, once for all when every
//     observation has the same weight), the target, the laser range and the reference kind are
//     read from the set's Observation, which must outlive the array. At 1e6 observations of one
//     weight 32 MB of fresh memory instead of 88 (a fresh MB costs 1-2 ms on these VMs), the same
//     values.
#ifndef EOCAL_SRC_POINTING_ARRAY_H_
#define EOCAL_SRC_POINTING_ARRAY_H_

#include <glog/logging.h>

#include <memory>
#include <vector>

#include "base/large_array.h"
#include "eocal/observations.h"
#include "model/pointing_residual.h"

namespace eocal {
namespace internal {

class PointingArray {
 public:
  // n observations, owned: each must be set by Emplace() before it is read.
  explicit PointingArray(size_t n)
      : size_(n), owned_(std::make_unique<LargeArray<PointingObservation>>(n)) {}
  // The solver's view of every observation of `observations` (MakePointingObservation() with
  // these arguments and reference_sigma[i], empty when every reference is exact, and
  // reference_sigma_vertical[i], empty when isotropic: ObservationSet::reference_sigma and
  // reference_sigma_vertical), derived on up to num_threads threads.
  static std::unique_ptr<PointingArray> View(const std::vector<Observation>& observations,
                                             const std::vector<double>& reference_sigma,
                                             const std::vector<double>& reference_sigma_vertical,
                                             double sigma_rad, double sigma_range, bool use_range,
                                             double weight_scale, int num_threads);
  PointingArray(const PointingArray&) = delete;
  PointingArray& operator=(const PointingArray&) = delete;

  size_t size() const { return size_; }
  // Observation i, assembled by value (bind it to a const reference).
  PointingObservation operator[](size_t i) const {
    if (owned_) return (*owned_)[i];
    const Observation& o = (*observations_)[i];
    const Trig& d = (*trig_)[i];
    const Whitening& s = scales_ ? (*scales_)[i] : uniform_scales_;
    PointingObservation p;
    for (int k = 0; k < 3; ++k) p.target_in_local[k] = o.target_in_local[k];
    p.cos_az = d.cos_az, p.sin_az = d.sin_az, p.cos_el = d.cos_el, p.sin_el = d.sin_el;
    p.has_range = use_range_ && o.has_gimbal_range();
    p.gimbal_range = p.has_range ? o.gimbal_range : 0.0;
    p.angle_scale = s.angle, p.range_scale = s.range;
    p.el_ratio = s.el_ratio, p.range_from_el = s.range_from_el;
    p.reference_is_direction = o.reference_is_direction;
    return p;
  }
  // Sets observation i of an owned array (a view's observations are the set's).
  void Emplace(size_t i, const PointingObservation& o) {
    CHECK(owned_) << "PointingArray::Emplace on a view";
    owned_->Emplace(i, o);
  }

 private:
  struct Trig {
    double cos_az, sin_az, cos_el, sin_el;
  };
  PointingArray() = default;

  size_t size_ = 0;
  std::unique_ptr<LargeArray<PointingObservation>> owned_;
  const std::vector<Observation>* observations_ = nullptr;
  std::unique_ptr<LargeArray<Trig>> trig_;
  // Per observation; null when every observation's are uniform_scales_.
  std::unique_ptr<LargeArray<Whitening>> scales_;
  Whitening uniform_scales_;
  bool use_range_ = false;
};

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_POINTING_ARRAY_H_
