// Builds against the *installed* swayless package and checks one paper number.
#include <cmath>
#include <cstdio>
#include <swayless/swayless.hpp>

int main() {
  const auto f = swayless::design_tdf(2 * M_PI, 0.1, 0.25);  // paper section II-B
  const bool ok = std::abs(f.T - 0.50252) < 1e-5 && std::abs(240 * f.A1 - 122.5435) < 1e-3;
  std::printf("installed swayless %s: T = %.5f s, A1*v_max = %.4f -> %s\n", swayless::version, f.T, 240 * f.A1,
              ok ? "ok" : "WRONG");
  return ok ? 0 : 1;
}
