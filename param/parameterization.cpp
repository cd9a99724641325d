#include "param/parameterization.h"

namespace qr {

UV apply_transition(const Transition& t, const UV& x, bool inverse) {
  // R (u, v) = (-v, u). Forward: R^r x + t; inverse: R^-r (x - t).
  UV y = inverse ? UV{x.u - t.t[0], x.v - t.t[1]} : x;
  const int turns = ((inverse ? -t.r : t.r) % 4 + 4) % 4;
  for (int k = 0; k < turns; ++k) y = UV{-y.v, y.u};
  if (!inverse) y = UV{y.u + t.t[0], y.v + t.t[1]};
  return y;
}

}  // namespace qr
