// The cross-validated model comparison (solvers/model_comparison.h): the
// fold refits on the thread pool give the serial loop's scores exactly, and
// a failing candidate carries the note of its first failing fold.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <stdexcept>

#include "compasscal/core/conventions.h"
#include "compasscal/solvers/model_comparison.h"

using namespace compasscal;

namespace {

/// n stations of one segment, each one virtual cast whose SADCP velocity is
/// its LADCP velocity under a constant heading error of true_c_deg.
struct Stations {
  std::vector<VirtualCast> casts;
  std::vector<JointStation> js;
  Stations(int n, double true_c_deg) {
    casts.resize(n);
    for (int k = 0; k < n; ++k) {
      VirtualCast& v = casts[k];
      v.drift = Complex(0.01 * k, -0.02);
      for (int j = 0; j < 36; ++j) {
        v.heading_deg.push_back(10.0 * j + k);
        v.weight.push_back(std::polar(0.01, 0.3 * j));
      }
      v.sadcp = v.evaluate(HeadingModel::constant(true_c_deg));
      v.sadcp_sigma = 0.01;
    }
    for (int k = 0; k < n; ++k) {
      JointStation j;
      j.segment = 0;
      j.time_days = k;
      j.casts = {&casts[k]};
      js.push_back(j);
    }
  }
};

/// A constant candidate whose value depends on the training set (its mean
/// station time), so that every fold's refit differs.
ModelCandidate drifting(const std::string& name, double c_deg) {
  return {name,
          [c_deg](const std::vector<JointStation>& train) {
            CandidateFit f;
            f.ok = true;
            double t = 0;
            for (const auto& j : train) t += j.time_days;
            for (std::size_t i = 0; i < train.size(); ++i)
              f.params.push_back({c_deg + 0.01 * t / train.size()});
            return f;
          },
          [](const std::vector<double>& p, double) { return HeadingModel::constant(p[0]); }};
}

/// A candidate whose every station sits at c_deg (a constant heading error).
ModelCandidate fixedAt(double c_deg) {
  return {"c",
          [c_deg](const std::vector<JointStation>& train) {
            CandidateFit f;
            f.ok = true;
            f.params.assign(train.size(), {c_deg});
            return f;
          },
          [](const std::vector<double>& p, double) { return HeadingModel::constant(p[0]); }};
}

/// Fails in every fold from `first_bad` on, saying which.
ModelCandidate failingFrom(int first_bad, int folds) {
  return {"failing",
          [first_bad, folds](const std::vector<JointStation>& train) {
            std::set<double> in;
            for (const auto& j : train) in.insert(j.time_days);
            int fold = 0;  // the held-out fold: station k (time k) of fold k mod K
            while (in.count(fold)) ++fold;
            fold %= folds;
            CandidateFit f;
            f.ok = fold < first_bad;
            if (!f.ok) f.note = "fold " + std::to_string(fold) + " failed";
            for (std::size_t i = 0; f.ok && i < train.size(); ++i) f.params.push_back({0.0});
            return f;
          },
          [](const std::vector<double>& p, double) { return HeadingModel::constant(p[0]); }};
}

/// A candidate of the given parameters per station whose every station
/// sits at c_deg + 0.05 deg per training station (so that fold refits of
/// equal size agree).
ModelCandidate constantCandidate(double c_deg, int parameters) {
  ModelCandidate m{"c",
                   [c_deg](const std::vector<JointStation>& train) {
                     CandidateFit f;
                     f.ok = true;
                     f.params.assign(train.size(), {c_deg + 0.05 * train.size()});
                     return f;
                   },
                   [](const std::vector<double>& p, double) { return HeadingModel::constant(p[0]); }};
  m.parameters_per_station = parameters;
  return m;
}

}  // namespace

TEST(ModelComparison, ThreadsGiveTheSerialScoresExactly) {
  const Stations S(23, 3.0);
  const std::vector<ModelCandidate> cand = {drifting("near", 3.0), drifting("far", 9.0),
                                            failingFrom(2, 5)};
  ComparisonSettings serial;
  serial.threads = 1;
  ComparisonSettings pooled = serial;
  pooled.threads = 3;
  const auto a = compareModels(S.js, 1, cand, serial);
  const auto b = compareModels(S.js, 1, cand, pooled);
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(a[0].best, 0);  // the candidate near the truth
  EXPECT_EQ(b[0].best, 0);
  for (std::size_t c = 0; c < cand.size(); ++c) {
    const ModelScore &x = a[0].score[c], &y = b[0].score[c];
    EXPECT_EQ(x.ok, y.ok);
    EXPECT_EQ(x.note, y.note);
    EXPECT_EQ(x.stations, y.stations);
    if (x.ok) {
      EXPECT_EQ(x.cv, y.cv);  // bit for bit
      EXPECT_EQ(x.delta, y.delta);
      EXPECT_EQ(x.delta_se, y.delta_se);
    }
  }
  EXPECT_EQ(a[0].score[0].stations, 23);
  EXPECT_GT(a[0].score[1].cv, a[0].score[0].cv);
  // the failing candidate: the note of its first failing fold (2), as a
  // serial loop that stops there says, not of a later one
  EXPECT_FALSE(b[0].score[2].ok);
  EXPECT_EQ(b[0].score[2].note, "fold 2 failed");
}

TEST(ModelComparison, HeldOutScoreIsTheRobustMisfitOfTheInterpolatedFit) {
  // a candidate exactly at the truth scores zero; one 1 deg off scores the
  // squared misfit in sigma units (all inside the Huber scale)
  const Stations S(10, 2.0);
  ComparisonSettings s;
  s.threads = 2;
  s.loss_scale_cm_s = 1e6;  // plain squares
  const auto r = compareModels(S.js, 1, {fixedAt(2.0), fixedAt(3.0)}, s);
  EXPECT_NEAR(r[0].score[0].cv, 0.0, 1e-18);
  double expected = 0;
  for (const auto& v : S.casts)
    expected += std::norm(v.evaluate(HeadingModel::constant(3.0)) - v.sadcp) /
                (v.sadcp_sigma * v.sadcp_sigma);
  EXPECT_NEAR(r[0].score[1].cv, expected, 1e-9 * expected);
  EXPECT_EQ(r[0].best, 0);
}

TEST(ModelComparison, OneStandardErrorRulePrefersTheSimplerOfTiedModels) {
  // two candidates exactly at the truth (equal scores, the richer listed
  // first): the rule recommends the one of fewer parameters per station;
  // "lowest" keeps the first of the lowest.  A simpler one far off the
  // truth (excess far beyond its standard error) is not recommended.
  const Stations S(10, 2.0);
  ComparisonSettings s;
  s.threads = 1;
  s.loss_scale_cm_s = 1e6;  // plain squares
  const auto at = constantCandidate;
  // fold refits of 8 stations: both at 2.4; the scores are equal
  const auto tied = compareModels(S.js, 1, {at(2.0, 5), at(2.0, 2)}, s);
  EXPECT_EQ(tied[0].lowest, 0);
  EXPECT_EQ(tied[0].best, 1);
  s.rule = ChoiceRule::kLowest;
  EXPECT_EQ(compareModels(S.js, 1, {at(2.0, 5), at(2.0, 2)}, s)[0].best, 0);
  s.rule = ChoiceRule::kOneStandardError;
  // the simpler one 3 deg further off: its excess is many standard errors
  const auto apart = compareModels(S.js, 1, {at(1.6, 5), at(4.6, 2)}, s);
  ASSERT_TRUE(std::isfinite(apart[0].score[1].delta_se));
  EXPECT_GT(apart[0].score[1].delta, apart[0].score[1].delta_se);
  EXPECT_EQ(apart[0].best, 0);
  // one parameter per station (no heading dependence) is not preferred by
  // the rule, only where it is the lowest
  const auto flat = compareModels(S.js, 1, {at(2.0, 5), at(2.0, 1)}, s);
  EXPECT_EQ(flat[0].best, 0);
  EXPECT_EQ(compareModels(S.js, 1, {at(2.0, 1), at(2.0, 5)}, s)[0].best, 0);
}

TEST(ModelComparison, CandidateNotFittedInTheSegmentIsLeftOutNotBlocking) {
  // a candidate that scores no station of the segment (a card on too few
  // stations gives NaN there) is left out with the reason; the others are
  // compared on every station, not on none
  const Stations S(6, 2.0);
  ComparisonSettings s;
  s.threads = 1;
  const auto r = compareModels(S.js, 1, {fixedAt(2.0), fixedAt(NAN), fixedAt(3.0)}, s);
  EXPECT_TRUE(r[0].score[0].ok);
  EXPECT_FALSE(r[0].score[1].ok);
  EXPECT_EQ(r[0].score[1].note,
            "no station of the segment scored (with one held out, the others did not give the "
            "model an estimate there)");
  EXPECT_TRUE(r[0].score[2].ok);
  EXPECT_EQ(r[0].score[0].stations, 6);
  EXPECT_EQ(r[0].best, 0);
}

// A model is recommended only on a segment of at least two stations per
// parameter of a station (a card's five: ten; docs/design.md §12).  On
// eight stations the five-parameter candidate at the truth has the lowest
// score but the two-parameter one, 1 deg off, is recommended (under either
// rule); on ten stations the five-parameter one is.  The scores and the
// lowest are the same either way.
TEST(ModelComparison, FiveParametersPerStationNeedTenStationsToBeRecommended) {
  ComparisonSettings s;
  s.threads = 1;
  s.loss_scale_cm_s = 1e6;  // plain squares
  const std::vector<ModelCandidate> cand = {constantCandidate(2.0, 5), constantCandidate(3.0, 2)};
  for (ChoiceRule rule : {ChoiceRule::kOneStandardError, ChoiceRule::kLowest}) {
    s.rule = rule;
    const Stations few(8, 2.4);
    const auto r8 = compareModels(few.js, 1, cand, s);
    EXPECT_EQ(r8[0].lowest, 0);
    EXPECT_EQ(r8[0].best, 1);
    EXPECT_LT(r8[0].score[0].cv, r8[0].score[1].cv);
    const Stations enough(10, 2.4);
    const auto r10 = compareModels(enough.js, 1, cand, s);
    EXPECT_EQ(r10[0].lowest, 0);
    EXPECT_EQ(r10[0].best, 0);
  }
}

// A candidate set aside in a segment (its full fit did not converge, or is
// not identifiable there) is scored, but where it is the rule's choice the
// rule is applied again among the others (docs/design.md §12): here the
// lowest of the rest, a one-parameter candidate 0.6 deg off, not the
// two-parameter one 3 deg off that would have stood in before.  A set-aside
// candidate that is not the rule's choice changes nothing, and where every
// candidate is set aside the rule's choice stands.
TEST(ModelComparison, SetAsideChoiceGivesWayToTheRuleAmongTheRest) {
  const Stations S(10, 2.0);
  ComparisonSettings s;
  s.threads = 1;
  s.loss_scale_cm_s = 1e6;  // plain squares
  // fold refits of 8 stations: at 2.0 (the truth), 5.0 and 2.6
  std::vector<ModelCandidate> cand = {constantCandidate(1.6, 2), constantCandidate(4.6, 2),
                                      constantCandidate(2.2, 1)};
  const auto plain = compareModels(S.js, 1, cand, s);
  EXPECT_EQ(plain[0].best, 0);
  EXPECT_EQ(plain[0].set_aside, -1);
  cand[0].set_aside = {"not converged"};
  const auto aside = compareModels(S.js, 1, cand, s);
  EXPECT_EQ(aside[0].lowest, 0);
  EXPECT_EQ(aside[0].set_aside, 0);
  EXPECT_EQ(aside[0].set_aside_why, "not converged");
  EXPECT_EQ(aside[0].best, 2);
  for (std::size_t c = 0; c < cand.size(); ++c) EXPECT_EQ(aside[0].score[c].cv, plain[0].score[c].cv);
  // set aside but not the rule's choice: nothing changes
  cand[0].set_aside.clear();
  cand[1].set_aside = {"not identifiable"};
  const auto other = compareModels(S.js, 1, cand, s);
  EXPECT_EQ(other[0].best, 0);
  EXPECT_EQ(other[0].set_aside, -1);
  // every candidate set aside: the rule's choice stands
  for (auto& c : cand) c.set_aside = {"not converged"};
  const auto all = compareModels(S.js, 1, cand, s);
  EXPECT_EQ(all[0].best, 0);
  EXPECT_EQ(all[0].set_aside, -1);
}

namespace {

/// A sinusoid candidate whose every station sits at (a, b) deg.
ModelCandidate sinusoidAt(const std::string& name, double a_deg, double b_deg) {
  return {name,
          [a_deg, b_deg](const std::vector<JointStation>& train) {
            CandidateFit f;
            f.ok = true;
            f.params.assign(train.size(), {a_deg, b_deg});
            return f;
          },
          [](const std::vector<double>& p, double) { return HeadingModel::sinusoid(p[0], p[1]); }};
}

}  // namespace

// Stations without SADCP: not scored on the SADCP (a sum over no casts
// scored every model 0 until 2026-12-24); scored on their oscillation
// evidence where the run says so, by the Mahalanobis distance of the
// model's first harmonic from the evidence's (a, b) in its information.
TEST(ModelComparison, StationsWithoutSadcpAreScoredOnlyOnTheirOscillationEvidence) {
  std::vector<JointStation> js(12);
  for (int k = 0; k < 12; ++k) {
    js[k].segment = 0;
    js[k].time_days = k;
    js[k].has_oscillation = k % 3 != 0;  // 8 of 12 spun
    js[k].osc_a_deg = 3.0;
    js[k].osc_b_deg = -2.0;
    js[k].osc_info[0] = 4.0;  // sigma 0.5 deg in each, uncorrelated
    js[k].osc_info[2] = 4.0;
  }
  const std::vector<ModelCandidate> cand = {sinusoidAt("right", 3.0, -2.0),
                                            sinusoidAt("off", 3.5, -2.0),
                                            sinusoidAt("far", 13.0, -2.0)};
  ComparisonSettings s;
  s.threads = 1;
  const auto none = compareModels(js, 1, cand, s);
  for (const ModelScore& m : none[0].score) EXPECT_EQ(m.stations, 0) << m.model;
  EXPECT_EQ(none[0].best, -1);

  s.scored_on = HeldOutEvidence::kOscillation;
  const auto r = compareModels(js, 1, cand, s);
  ASSERT_EQ(r[0].score.size(), 3u);
  EXPECT_EQ(r[0].score[0].stations, 8);
  EXPECT_NEAR(r[0].score[0].cv, 0.0, 1e-9);
  // 0.5 deg off at sigma 0.5: d^2 = 1 per station, inside Huber's 2 sigma
  EXPECT_NEAR(r[0].score[1].cv, 8 * 1.0, 1e-6);
  // 10 deg off: 20 sigma, Huber's linear part 2 k |r| - k^2 = 80 - 4 per station
  EXPECT_NEAR(r[0].score[2].cv, 8 * 76.0, 1e-4);
  EXPECT_EQ(r[0].lowest, 0);
  EXPECT_EQ(r[0].score[0].model, "right");
  std::string why;
  ComparisonSettings bad = s;
  bad.scored_on = static_cast<HeldOutEvidence>(7);
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("scored_on"), std::string::npos) << why;
}
