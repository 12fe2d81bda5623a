// Internal: the Ceres problem of the refinement. ProblemBuilder is the one place that knows which
// parameters are free (RefineOptions::fixed, the fitted terms, and the translation when every
// reference is a direction), and names the free tangent-space coordinates.
#ifndef EOCAL_SRC_PROBLEM_BUILDER_H_
#define EOCAL_SRC_PROBLEM_BUILDER_H_

#include <ceres/ceres.h>

#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "eocal/refine.h"
#include "estimation/pointing_cost.h"
#include "estimation/solver_state.h"

namespace eocal {
namespace internal {

// The free tangent-space coordinates of a problem, in Ceres' order (the order of `blocks`).
struct Tangent {
  enum Block {
    kRotation = 0,
    kTranslation,
    kPitchOffset,
    kAxisTerms,
    kRangeTerms,
    kFirstOrderTerms
  };
  std::vector<std::string> names;  // "rotation about local x (East)", "tx", "CA", ...
  std::vector<int> block;          // Block
  std::vector<int> index;          // index within the block (axis, component, Term - kTermRC..)
  std::vector<double*> blocks;     // the non-constant parameter blocks
  int size() const { return static_cast<int>(names.size()); }
};

// The solves of one refinement, in order: what RefineSummary reports of them.
struct SolveLog {
  std::string termination;  // of the last solve: Ceres' termination type and message
  bool converged = false;   // the last solve converged
  int num_iterations = 0;   // over all solves
  std::vector<double> iteration_costs;
  double initial_cost = 0.0, final_cost = 0.0;  // of the first and the last solve
  void Add(const ceres::Solver::Summary& solve);
};

class ProblemBuilder {
 public:
  ProblemBuilder(const RefineOptions& options, const PointingArray& obs,
                 AzimuthConvention convention, bool translation_has_no_effect);
  // The same problem over other observations (e.g. a coarse sample of these), `obs` outliving it.
  ProblemBuilder ForObservations(const PointingArray& obs) const {
    return ProblemBuilder(options_, obs, convention_, translation_has_no_effect_);
  }

  // The problem over the observations with use[i] true, with `loss` (may be null) on each
  // observation's residuals; its batched blocks note their residuals in `record` when given
  // (BatchedPointingCost).
  std::unique_ptr<ceres::Problem> Build(SolverState* state, const std::vector<bool>& use,
                                        ceres::LossFunction* loss,
                                        std::shared_ptr<ResidualRecord> record = nullptr) const;
  // `intermediate`: a solve that another solve continues from (a warm-up, or the robust solve
  // before the refit) stops at kIntermediateTolerance, the last one at the options' tolerances.
  ceres::Solver::Summary Solve(ceres::Problem* problem, bool intermediate = false) const;
  // Builds, solves and adds the solve to *log (costs, iterations, termination).
  std::unique_ptr<ceres::Problem> BuildAndSolve(
      SolverState* state, const std::vector<bool>& use, ceres::LossFunction* loss, SolveLog* log,
      bool intermediate = false, std::shared_ptr<ResidualRecord> record = nullptr) const;
  // Relative cost change at which an intermediate solve stops (the options' function tolerance
  // when tighter): its parameters are then within a small fraction of a sigma of its optimum,
  // which the next solve, from there, reaches exactly.
  static constexpr double kIntermediateTolerance = 1e-6;
  // The free coordinates of a problem built by Build() on `state`.
  Tangent FreeTangent(SolverState* state) const;

  bool IsTermFree(int term) const { return options_.terms[term] && !options_.fixed.terms[term]; }
  bool IsTranslationFree(int k) const {
    return !options_.fixed.translation[k] && !translation_has_no_effect_;
  }

 private:
  void AddResiduals(ceres::Problem* problem, SolverState* state, const std::vector<bool>& use,
                    ceres::LossFunction* loss, std::shared_ptr<ResidualRecord> record) const;
  void AddBatchedResiduals(ceres::Problem* problem, SolverState* state,
                           const std::vector<bool>& use, ceres::LossFunction* loss,
                           std::shared_ptr<ResidualRecord> record) const;
  void HoldFixed(ceres::Problem* problem, SolverState* state) const;

  // The batched blocks of earlier problems, by their range of observations and loss, with their
  // observations: a block of a later problem with the same ones shares the cache.
  struct BlockKey {
    size_t begin, range;
    const void* loss;
    bool terms;
    bool operator<(const BlockKey& o) const {
      return std::tie(begin, range, loss, terms) < std::tie(o.begin, o.range, o.loss, o.terms);
    }
  };
  struct CachedBlock {
    std::shared_ptr<const std::vector<int>> indices;  // shared with the block's cost functions
    std::shared_ptr<BatchedCache> cache;
  };
  mutable std::map<BlockKey, CachedBlock> blocks_;

  const RefineOptions& options_;
  const PointingArray& obs_;
  AzimuthConvention convention_;
  bool translation_has_no_effect_;
};

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_PROBLEM_BUILDER_H_
