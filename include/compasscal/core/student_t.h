// compasscal: the two-sided 95% point of Student's t distribution.
//
// Where a standard error rests on few values (a cross-validated score
// difference over the stations of a small segment), the 95% limit is
// t_{nu}(0.975) standard errors, not 1.96: 12.71 at nu = 1, 3.18 at 3, 2.23
// at 10.  Values for nu = 1..10 from the standard table (e.g. Abramowitz &
// Stegun 1964, Table 26.10); beyond, the Cornish-Fisher expansion of the
// quantile in 1/nu (Abramowitz & Stegun 26.7.5) to three terms, within
// 1e-3 of the table from nu = 10 on.
#pragma once

namespace compasscal {

/// t_{nu}(0.975), nu degrees of freedom (>= 1; fractional nu above 10 are
/// taken as they are, below 10 rounded down); INFINITY for nu < 1 (no
/// degree of freedom: no limit), 1.959964 as nu -> infinity.
double studentT975(double nu);

}  // namespace compasscal
