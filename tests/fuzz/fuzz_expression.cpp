// libFuzzer target: the sizing expression parser (engine/config/expression.h).
// Compiles the input; when it compiles, evaluates it at a few points, some of
// them on the edge of the functions' domains (0, negative, huge). NaN and Inf
// results are fine (the config checks the factor's values, not the parser).
#include "engine/config/expression.h"

#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const scales::Expression e(text);
    static const double points[][4] = {{0, 0, 0, 0}, {1, -2, 0.5, 1}, {-1e300, 1e-300, 3, 0.5}, {1e308, -0.0, -7, 2}};
    volatile double sink = 0;
    for (const auto& p : points) sink = sink + e.evaluate(p[0], p[1], p[2], p[3]);
    (void)e.uses_t();
  } catch (const scales::ExpressionError&) {
  }
  return 0;
}
