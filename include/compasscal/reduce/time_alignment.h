// compasscal: aligning the LADCP clock with the CTD clock, and the package
// depth per LADCP ensemble.
//
// The LADCP and the CTD each see the vertical motion of the package: the
// LADCP as the vertical velocity of the water relative to itself (w, up
// positive; a descending package sees water rising, so w > 0 while it
// descends), the CTD as the rate of change of its depth (dz/dt, z positive
// down; > 0 while it descends).  Both carry the ship's heave (periods of a
// few seconds), which makes the lag correlation sharp.
//
// LAG SIGN.  The lag L (seconds) is defined by
//
//     t_ctd = t_ladcp + L,
//
// i.e. the instant an LADCP ensemble stamps t happened at CTD clock time
// t + L.  L > 0: the LADCP clock is behind (slow against) the CTD clock.  The
// package depth of an ensemble stamped t is the CTD depth at CTD time t + L.
// L includes any offset of the CTD's own time reference (see
// CnvTimeReference in ctd_cnv.h): reading the CTD with a reference 1 s later
// makes L 1 s larger, and the package depths come out the same.
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

namespace compasscal {

struct LadcpCast;

/// Pressure spikes of a CTD depth record: a scan whose depth (m) departs
/// from the median of the scans within window_s / 2 of it (s, > 0; at most
/// 21 of them, evenly spaced, so that a 24 Hz record costs no more) by more
/// than a package can move there, max(min_jump_m, max_speed_m_s x window_s
/// / 2), is set NaN.  Returns how many were.  NaN depths stay NaN and do not
/// count; time must be finite, strictly increasing and the size of depth
/// (else std::invalid_argument).  Sea-Bird records carry the odd spike (a
/// bad scan, a sensor glitch); two 9999 dbar scans in a 1 Hz record of a
/// 550 m cast made the lag search find -44 s instead of -1.6 s.
std::size_t removeDepthSpikes(const std::vector<double>& time, std::vector<double>* depth,
                              double window_s = 10.0, double max_speed_m_s = 4.0,
                              double min_jump_m = 5.0);

/// Package descent rate (m/s, positive when the package descends) from the
/// CTD: the least-squares slope of depth (m, positive down) against time
/// (s) over a centred window of width smooth_window_s (s, > 0; points with
/// |t_k - t_i| <= smooth_window_s / 2), so the estimate has no phase shift.
/// NaN depths are skipped; an output is NaN when fewer than 3 finite points
/// fall in its window.  time must be finite and strictly increasing and have
/// the size of depth; otherwise std::invalid_argument.
std::vector<double> ctdDescentRate(const std::vector<double>& time,
                                   const std::vector<double>& depth,
                                   double smooth_window_s);

/// Package descent rate per ensemble from the LADCP (m/s, positive when the
/// package descends): the median over the bins with finite w of the vertical
/// velocity of the water relative to the package (LadcpCast::w, up
/// positive).  NaN for an ensemble without a finite w.  Holds for up- and
/// down-looking heads alike (w is earth-referenced).
std::vector<double> ladcpDescentRate(const LadcpCast& cast);

/// Options of the lag search.
struct LagSearchOptions {
  double max_lag_s = 60.0;         ///< search lags in [-max_lag_s, +max_lag_s] (s, > 0)
  double step_s = 0.0;             ///< lag step (s); 0 = the CTD scan interval
                                   ///< (median difference of the CTD times)
  double smooth_window_s = 3.0;    ///< window of ctdDescentRate (s)
  std::size_t min_overlap = 30;    ///< fewest ensemble pairs in one correlation
};

/// Result of the lag search.  lags/correlations hold the whole curve.
struct LagEstimate {
  double lag_s = 0;            ///< L of t_ctd = t_ladcp + L (s), the grid peak
                               ///< refined by a parabola through it and its
                               ///< two neighbours (within half a step)
  double grid_lag_s = 0;       ///< the best lag on the search grid (s)
  double correlation = 0;      ///< Pearson correlation at the grid peak, [-1, 1];
                               ///< the search maximises r (not |r|), so a low or
                               ///< negative peak hints at a sign error in ladcp_w
  std::size_t overlap = 0;     ///< ensemble pairs used at the grid peak
  bool at_edge = false;        ///< the peak is at +-max_lag_s: widen the search
  /// At the grid peak, the RMS (about its mean) of the CTD descent rate
  /// over that of the LADCP's: near 1 where both measure the same motion,
  /// 10 for a pressure in kPa read as dbar (the correlation does not see a
  /// scale); NaN without variance.  (estimateHeadLag: the main head's w
  /// over the other head's.)
  double rate_ratio = NAN;
  std::vector<double> lags;          ///< s
  std::vector<double> correlations;  ///< NaN where overlap < min_overlap
};

/// Estimate the LADCP-to-CTD clock lag L (see LAG SIGN above) by maximising
/// the Pearson correlation between the LADCP descent rate ladcp_w (m/s per
/// ensemble, e.g. ladcpDescentRate(); NaN = missing) at ladcp_time (UTC s)
/// and the CTD descent rate (ctdDescentRate of ctd_depth, m positive down, at
/// ctd_time, UTC s) linearly interpolated at ladcp_time + L, over lags
/// -max_lag_s .. +max_lag_s in steps of step_s.
/// Throws std::invalid_argument for mismatched sizes, non-increasing CTD
/// time or bad options, and std::runtime_error when no lag has min_overlap
/// valid pairs.
LagEstimate estimateLadcpCtdLag(const std::vector<double>& ladcp_time,
                                const std::vector<double>& ladcp_w,
                                const std::vector<double>& ctd_time,
                                const std::vector<double>& ctd_depth,
                                const LagSearchOptions& options = {});

/// The median of t's steps (s; NaN with fewer than two times): a record's
/// sampling interval, CTD scans or LADCP ensembles.
double medianInterval(const std::vector<double>& t);

/// Estimate the clock lag between the two heads of one package, L of
/// t_main = t_other + L (s; the other head's ensemble stamped t happened at
/// the main head's clock time t + L, so other.time + L is on the main
/// clock), by maximising the Pearson correlation of the other head's
/// descent rate other_w (m/s per ensemble, ladcpDescentRate; NaN = missing)
/// with the main head's main_w linearly interpolated at other_time + L, over
/// -max_lag_s .. +max_lag_s in steps of step_s (0 = the main head's median
/// ensemble interval).  Both heads see the package's vertical motion (the
/// winch and the ship's heave).  smooth_window_s is not used.  main_time
/// must be finite and strictly increasing; throws as estimateLadcpCtdLag.
LagEstimate estimateHeadLag(const std::vector<double>& main_time,
                            const std::vector<double>& main_w,
                            const std::vector<double>& other_time,
                            const std::vector<double>& other_w,
                            const LagSearchOptions& options = {});

/// Package depth (m, positive down) at each LADCP ensemble time t (UTC s):
/// the CTD depth linearly interpolated at CTD time t + lag_s (see LAG SIGN).
/// NaN where t + lag_s is outside the CTD record, where a bracketing CTD
/// depth is NaN, or where the bracketing CTD scans are more than max_gap_s
/// (s) apart.  ctd_time must be strictly increasing (std::invalid_argument).
std::vector<double> packageDepthAtEnsembles(const std::vector<double>& ladcp_time,
                                            const std::vector<double>& ctd_time,
                                            const std::vector<double>& ctd_depth,
                                            double lag_s, double max_gap_s = 5.0);

}  // namespace compasscal
