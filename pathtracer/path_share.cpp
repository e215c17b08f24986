#include "pathtracer/path_share.h"

namespace bs::pt {

MisPath mis_path(const CameraPath* cp, int i, const LightEnd& y, const Joint& c, double F, bool joins) {
  MisPath P;
  P.k = i + y.j;
  P.F = F;
  P.joins = joins;
  for (int m = 1; m <= i; ++m) P.pc[m] = cp->rec[m].pc;
  for (int m = 1; m <= i - 2; ++m) P.pl[m] = cp->rec[m].pl;
  if (i >= 2) P.pl[i - 1] = c.pl_i1;
  if (i >= 1) P.pl[i] = c.pl_i;
  if (y.sub) {
    y.sub->fill_fixed(P, i, y.j);
  } else {
    P.pl[P.k] = y.pl_y1;
  }
  if (y.j >= 2) P.pc[i + 1] = c.pc_y;
  if (y.j >= 3) P.pc[i + 2] = c.pc_y1;
  P.pc_C = c.pc_C;
  return P;
}

double join_share_closed(const CameraPath& cp, int i, const SubpathRef& sub, int j, const Joint& c) {
  const LightVertex& v = sub.v[j];
  // Techniques below X_i, over p_{X_i}: the fixed sums to x_{i-2}, then the
  // two camera vertices whose light densities the join sets.
  double below;
  if (i == 1) {
    below = (cp.F > 0 ? 1.0 : 0.0) * cp.F * c.pl_i / cp.rec[1].pc;
  } else {
    const double a = i == 2 ? (cp.F > 0 ? 1.0 : 0.0) : 1.0;
    const double first = (i == 2 ? cp.F : 1.0) * c.pl_i1 / cp.rec[i - 1].pc;
    below = ((cp.below[i - 2] + a) * first + 1) * c.pl_i / cp.rec[i].pc;
  }
  // Techniques above X_i: the two light vertices whose camera densities the
  // join sets, then the subpath's fixed sums.
  double above;
  if (j == 1) {
    above = c.pc_C / v.pl;
  } else if (j == 2) {
    above = c.pc_y / v.pl * (1 + c.pc_C / sub.v[1].pl);
  } else {
    const double s1 = c.pc_y1 / sub.v[j - 1].pl;
    above = c.pc_y / v.pl * (1 + s1 * (1 + sub.above[j - 2]));
  }
  return 1 / (1 + below + above);
}

}  // namespace bs::pt
