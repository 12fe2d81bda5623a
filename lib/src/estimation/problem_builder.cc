#include "estimation/problem_builder.h"

#include <ceres/manifold.h>
#include <glog/logging.h>

#include <algorithm>

#include "estimation/pointing_cost.h"

namespace eocal {
namespace internal {
namespace {

// Holds the listed coordinates of a block: constant when all are, a subset manifold otherwise.
void HoldCoordinates(ceres::Problem* problem, double* block, int size,
                     const std::vector<int>& held) {
  if (static_cast<int>(held.size()) == size) {
    problem->SetParameterBlockConstant(block);
  } else if (!held.empty()) {
    problem->SetManifold(block, new ceres::SubsetManifold(size, held));
  }
}

}  // namespace

ProblemBuilder::ProblemBuilder(const RefineOptions& options, const PointingArray& obs,
                               AzimuthConvention convention, bool translation_has_no_effect)
    : options_(options),
      obs_(obs),
      convention_(convention),
      translation_has_no_effect_(translation_has_no_effect) {}

std::unique_ptr<ceres::Problem> ProblemBuilder::Build(
    SolverState* state, const std::vector<bool>& use, ceres::LossFunction* loss,
    std::shared_ptr<ResidualRecord> record) const {
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::TAKE_OWNERSHIP;
  auto problem = std::make_unique<ceres::Problem>(po);
  problem->AddParameterBlock(state->q, 4, new ceres::QuaternionManifold());
  problem->AddParameterBlock(state->t, 3);
  problem->AddParameterBlock(state->d, 1);
  if (state->with_terms) {
    problem->AddParameterBlock(state->terms, kNumAxisTerms);
    problem->AddParameterBlock(state->range_terms, 2);
  }
  if (state->has_first_order())
    problem->AddParameterBlock(state->first_order.data(),
                               static_cast<int>(state->first_order.size()));
  AddResiduals(problem.get(), state, use, loss, record);
  HoldFixed(problem.get(), state);
  return problem;
}

void ProblemBuilder::AddResiduals(ceres::Problem* problem, SolverState* state,
                                  const std::vector<bool>& use, ceres::LossFunction* loss,
                                  std::shared_ptr<ResidualRecord> record) const {
  if (state->has_first_order()) {  // one analytic block per observation
    for (size_t i = 0; i < obs_.size(); ++i) {
      if (!use[i]) continue;
      problem->AddResidualBlock(MakeFirstOrderTermsCost(obs_[i], state->first_order_ids), loss,
                                {state->q, state->t, state->d, state->terms, state->range_terms,
                                 state->first_order.data()});
    }
    return;
  }
  const bool per_observation =
      options_.evaluation == RefineOptions::Evaluation::kAutoDiffPerObservation;
  if (per_observation) {
    for (size_t i = 0; i < obs_.size(); ++i) {
      if (!use[i]) continue;
      if (state->with_terms) {
        problem->AddResidualBlock(MakePointingTermsCost(obs_[i]), loss, state->q, state->t,
                                  state->d, state->terms, state->range_terms);
      } else {
        problem->AddResidualBlock(MakePointingCost(obs_[i], convention_), loss, state->q, state->t,
                                  state->d);
      }
    }
    return;
  }
  AddBatchedResiduals(problem, state, use, loss, record);
}

// Blocks over fixed ranges of observations (about observations_per_block used ones each), so that
// a change of the used set changes only the blocks it falls in: the others keep their cache.
void ProblemBuilder::AddBatchedResiduals(ceres::Problem* problem, SolverState* state,
                                         const std::vector<bool>& use, ceres::LossFunction* loss,
                                         std::shared_ptr<ResidualRecord> record) const {
  const size_t n = obs_.size();
  const size_t used = static_cast<size_t>(std::count(use.begin(), use.end(), true));
  const size_t per_block = static_cast<size_t>(options_.observations_per_block);
  const size_t range = per_block * std::max<size_t>(1, n / std::max<size_t>(1, used));
  std::vector<int> indices;
  for (size_t begin = 0; begin < n; begin += range) {
    const size_t end = std::min(n, begin + range);
    indices.clear();
    for (size_t i = begin; i < end; ++i)
      if (use[i]) indices.push_back(static_cast<int>(i));
    if (indices.empty()) continue;
    CachedBlock& block = blocks_[BlockKey{begin, range, loss, state->with_terms}];
    if (!block.cache || *block.indices != indices) {
      block.indices = std::make_shared<const std::vector<int>>(indices);
      block.cache = std::make_shared<BatchedCache>();
    }
    const BatchedModel model = !state->with_terms ? BatchedModel::kPlain
                               : IsTermFree(kTermRC) || IsTermFree(kTermRS)
                                   ? BatchedModel::kTerms
                                   : BatchedModel::kTermsRangeHeld;
    auto* cost = new BatchedPointingCost(&obs_, block.indices, convention_, loss, block.cache,
                                         model, record);
    if (state->with_terms) {
      problem->AddResidualBlock(cost, nullptr,
                                {state->q, state->t, state->d, state->terms, state->range_terms});
    } else {
      problem->AddResidualBlock(cost, nullptr, state->q, state->t, state->d);
    }
  }
}

void ProblemBuilder::HoldFixed(ceres::Problem* problem, SolverState* state) const {
  if (options_.fixed.rotation) problem->SetParameterBlockConstant(state->q);
  if (options_.fixed.pitch_offset) problem->SetParameterBlockConstant(state->d);
  std::vector<int> held_t;
  for (int k = 0; k < 3; ++k)
    if (!IsTranslationFree(k)) held_t.push_back(k);
  HoldCoordinates(problem, state->t, 3, held_t);
  if (!state->with_terms) return;
  std::vector<int> held_axis, held_range;
  for (int k = 0; k < kNumAxisTerms; ++k)
    if (!IsTermFree(k)) held_axis.push_back(k);
  for (int k = kTermRC; k <= kTermRS; ++k)
    if (!IsTermFree(k)) held_range.push_back(k - kTermRC);
  HoldCoordinates(problem, state->terms, kNumAxisTerms, held_axis);
  HoldCoordinates(problem, state->range_terms, 2, held_range);
  std::vector<int> held_first_order;
  for (size_t k = 0; k < state->first_order_ids.size(); ++k)
    if (!IsTermFree(state->first_order_ids[k])) held_first_order.push_back(static_cast<int>(k));
  if (state->has_first_order())
    HoldCoordinates(problem, state->first_order.data(), static_cast<int>(state->first_order.size()),
                    held_first_order);
}

ceres::Solver::Summary ProblemBuilder::Solve(ceres::Problem* problem, bool intermediate) const {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = options_.max_iterations;
  so.function_tolerance = intermediate
                              ? std::max(options_.function_tolerance, kIntermediateTolerance)
                              : options_.function_tolerance;
  so.parameter_tolerance = intermediate
                               ? std::max(options_.parameter_tolerance, kIntermediateTolerance)
                               : options_.parameter_tolerance;
  so.gradient_tolerance = 1e-16;
  // The problem is small in parameters and well scaled: start with nearly Gauss-Newton steps.
  so.initial_trust_region_radius = 1e8;
  // No more threads than residual blocks (a survey of a few hundred observations is one block):
  // Ceres would start a thread of its pool for each problem and give it no work.
  so.num_threads = std::max(1, std::min(options_.num_threads, problem->NumResidualBlocks()));
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, problem, &summary);
  VLOG(2) << summary.FullReport();
  return summary;
}

std::unique_ptr<ceres::Problem> ProblemBuilder::BuildAndSolve(
    SolverState* state, const std::vector<bool>& use, ceres::LossFunction* loss, SolveLog* log,
    bool intermediate, std::shared_ptr<ResidualRecord> record) const {
  std::unique_ptr<ceres::Problem> problem = Build(state, use, loss, std::move(record));
  log->Add(Solve(problem.get(), intermediate));
  return problem;
}

Tangent ProblemBuilder::FreeTangent(SolverState* state) const {
  Tangent t;
  auto add = [&](const std::string& name, int block, int index) {
    t.names.push_back(name);
    t.block.push_back(block);
    t.index.push_back(index);
  };
  if (!options_.fixed.rotation) {
    t.blocks.push_back(state->q);
    const char* axes[3] = {"rotation about local x (East)", "rotation about local y (North)",
                           "rotation about local z (Up)"};
    for (int k = 0; k < 3; ++k) add(axes[k], Tangent::kRotation, k);
  }
  bool any_t = false;
  for (int k = 0; k < 3; ++k) any_t = any_t || IsTranslationFree(k);
  if (any_t) t.blocks.push_back(state->t);
  for (int k = 0; k < 3; ++k)
    if (IsTranslationFree(k)) add(ParameterName(kTx + k), Tangent::kTranslation, k);
  if (!options_.fixed.pitch_offset) {
    t.blocks.push_back(state->d);
    add(ParameterName(kPitchOffset), Tangent::kPitchOffset, 0);
  }
  if (!state->with_terms) return t;
  if (IsTermFree(kTermRC) || IsTermFree(kTermRS)) t.blocks.push_back(state->range_terms);
  for (int k = kTermRC; k <= kTermRS; ++k)
    if (IsTermFree(k)) add(TermName(k), Tangent::kRangeTerms, k - kTermRC);
  bool any_axis = false;
  for (int k = 0; k < kNumAxisTerms; ++k) any_axis = any_axis || IsTermFree(k);
  if (any_axis) t.blocks.push_back(state->terms);
  for (int k = 0; k < kNumAxisTerms; ++k)
    if (IsTermFree(k)) add(TermName(k), Tangent::kAxisTerms, k);
  bool any_first_order = false;
  for (size_t k = 0; k < state->first_order_ids.size(); ++k) {
    if (!IsTermFree(state->first_order_ids[k])) continue;
    if (!any_first_order) t.blocks.push_back(state->first_order.data());
    any_first_order = true;
    add(TermName(state->first_order_ids[k]), Tangent::kFirstOrderTerms, static_cast<int>(k));
  }
  return t;
}

void SolveLog::Add(const ceres::Solver::Summary& s) {
  if (iteration_costs.empty()) initial_cost = s.initial_cost;
  final_cost = s.final_cost;
  num_iterations += static_cast<int>(s.iterations.size());
  for (const ceres::IterationSummary& it : s.iterations) iteration_costs.push_back(it.cost);
  termination = ceres::TerminationTypeToString(s.termination_type) + std::string(": ") + s.message;
  converged = s.termination_type == ceres::CONVERGENCE;
}

}  // namespace internal
}  // namespace eocal
