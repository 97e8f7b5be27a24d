// The solvers' option names and the validation of their settings.
#include <cmath>
#include <string>

#include "compasscal/solvers/dual_head_fit.h"
#include "compasscal/solvers/hard_iron_fit.h"
#include "compasscal/solvers/hard_iron_walk.h"
#include "compasscal/solvers/joint_fit.h"
#include "compasscal/solvers/robust_loss.h"

namespace compasscal {

const std::vector<EnumName<RobustLoss>>& enumNames(RobustLoss) {
  static const std::vector<EnumName<RobustLoss>> t = {
      {RobustLoss::kNone, "none"}, {RobustLoss::kHuber, "huber"}, {RobustLoss::kCauchy, "cauchy"}};
  return t;
}

const std::vector<EnumName<WalkStep>>& enumNames(WalkStep) {
  static const std::vector<EnumName<WalkStep>> t = {{WalkStep::kDay, "day"},
                                                    {WalkStep::kStation, "station"}};
  return t;
}

const std::vector<EnumName<JointStart>>& enumNames(JointStart) {
  static const std::vector<EnumName<JointStart>> t = {{JointStart::kGrid, "grid"},
                                                      {JointStart::kZero, "zero"}};
  return t;
}

const std::vector<EnumName<CovarianceMethod>>& enumNames(CovarianceMethod) {
  static const std::vector<EnumName<CovarianceMethod>> t = {
      {CovarianceMethod::kTridiagonal, "tridiagonal"}, {CovarianceMethod::kCeres, "ceres"}};
  return t;
}

namespace {

/// Collects the first problem: check(ok, what) records `what` unless ok.
class Checker {
 public:
  explicit Checker(std::string* error) : error_(error) {}
  void check(bool ok, const std::string& what) {
    if (ok || !valid_) return;
    valid_ = false;
    if (error_) *error_ = what;
  }
  template <class E>
  void option(E value, const char* name) {
    check(enumValid(value), std::string(name) + " must be " + enumChoices<E>());
  }
  bool valid() const { return valid_; }

 private:
  std::string* error_;
  bool valid_ = true;
};

bool positive(double x) { return x > 0 && std::isfinite(x); }

void checkCandidates(Checker* c, bool automatic, const std::vector<double>& candidates,
                     const char* name) {
  if (!automatic) return;
  c->check(!candidates.empty(), std::string(name) + ": no candidates for the automatic choice");
  for (double q : candidates) c->check(positive(q), std::string(name) + ": candidates must be > 0");
}

/// What the joint fit and the walk share: the loss and Ceres' stopping rules.
void checkSolve(Checker* c, RobustLoss loss, double loss_scale_cm_s, WalkStep step,
                CovarianceMethod covariance, int max_iterations, double function_tolerance) {
  c->option(loss, "loss");
  c->option(step, "step");
  c->option(covariance, "covariance");
  c->check(positive(loss_scale_cm_s), "loss_scale_cm_s must be > 0");
  c->check(max_iterations >= 1, "max_iterations must be >= 1");
  c->check(function_tolerance > 0 && function_tolerance < 1, "function_tolerance must be in (0, 1)");
}

}  // namespace

bool JointFitSettings::IsValid(std::string* error) const {
  Checker c(error);
  checkSolve(&c, loss, loss_scale_cm_s, step, covariance, max_iterations, function_tolerance);
  c.option(start, "start");
  c.check(auto_q || positive(q_deg), "q_deg must be > 0");
  checkCandidates(&c, auto_q, q_candidates_deg, "q_candidates_deg");
  checkCandidates(&c, auto_q, oscillation_sigma_factors, "oscillation_sigma_factors");
  c.check(positive(zero_prior_deg), "zero_prior_deg must be > 0");
  c.check(drift_prior >= 0 && std::isfinite(drift_prior), "drift_prior must be >= 0");
  return c.valid();
}

bool HardIronFitSettings::IsValid(std::string* error) const {
  Checker c(error);
  c.option(loss, "loss");
  c.check(positive(loss_scale_cm_s), "loss_scale_cm_s must be > 0");
  c.check(max_iterations >= 1, "max_iterations must be >= 1");
  return c.valid();
}

bool HardIronWalkSettings::IsValid(std::string* error) const {
  Checker c(error);
  checkSolve(&c, loss, loss_scale_cm_s, step, covariance, max_iterations, function_tolerance);
  c.check(walk_auto || positive(walk_nT_per_sqrt_day), "walk_nT_per_sqrt_day must be > 0");
  checkCandidates(&c, walk_auto, walk_candidates_nT, "walk_candidates_nT");
  checkCandidates(&c, walk_auto, oscillation_sigma_factors, "oscillation_sigma_factors");
  c.check(positive(zero_prior_nT), "zero_prior_nT must be > 0");
  c.check(drift_nT_per_day >= 0 && std::isfinite(drift_nT_per_day), "drift_nT_per_day must be >= 0");
  return c.valid();
}

bool DualHeadSettings::IsValid(std::string* error) const {
  std::string joint_error;
  const bool joint_ok = joint.IsValid(&joint_error);  // (before its reason is read)
  Checker c(error);
  c.check(joint_ok, "joint: " + joint_error);
  c.check(positive(comparison_floor_deg), "comparison_floor_deg must be > 0");
  c.check(positive(comparison_loss_sigmas), "comparison_loss_sigmas must be > 0");
  c.check(comparison_min_pairs >= 1, "comparison_min_pairs must be >= 1");
  for (std::size_t g = 0; g < segment_walk.size(); ++g) {
    const SegmentWalk& w = segment_walk[g];
    const std::string at = "segment_walk[" + std::to_string(g) + "]: ";
    c.check(!w.q_deg.empty() && w.q_deg.size() == w.weight.size(),
            at + "q_deg and weight must be non-empty and of one size");
    double total = 0;
    for (double q : w.q_deg) c.check(positive(q), at + "q_deg must be > 0");
    for (double v : w.weight) {
      c.check(std::isfinite(v) && v >= 0, at + "weight must be >= 0");
      if (std::isfinite(v)) total += v;
    }
    c.check(total > 0, at + "weight must not be all 0");
    c.check(positive(w.oscillation_sigma_factor), at + "oscillation_sigma_factor must be > 0");
  }
  return c.valid();
}

}  // namespace compasscal
