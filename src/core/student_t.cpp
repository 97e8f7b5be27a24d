#include "compasscal/core/student_t.h"

#include <cmath>

namespace compasscal {

double studentT975(double nu) {
  if (!(nu >= 1)) return INFINITY;
  static const double kTable[10] = {12.706205, 4.302653, 3.182446, 2.776445, 2.570582,
                                    2.446912,  2.364624, 2.306004, 2.262157, 2.228139};
  if (nu < 10) return kTable[static_cast<int>(nu) - 1];
  const double z = 1.959963985, z3 = z * z * z, z5 = z3 * z * z, z7 = z5 * z * z;
  return z + (z3 + z) / (4 * nu) + (5 * z5 + 16 * z3 + 3 * z) / (96 * nu * nu) +
         (3 * z7 + 19 * z5 + 17 * z3 - 15 * z) / (384 * nu * nu * nu);
}

}  // namespace compasscal
