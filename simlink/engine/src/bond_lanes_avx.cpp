// The AVX (4-lane) bond kernel. This file alone is built with -mavx (simlink/CMakeLists.txt);
// bond_lanes.cpp calls it only after checking the CPU.
#include "bond_lanes_impl.hpp"

#ifndef __AVX__
#error "bond_lanes_avx.cpp must be built with -mavx"
#endif

namespace furrow::simlink::bond_lanes {
namespace {
void run_avx(const Batch& a, std::size_t begin, std::size_t end) { Kernel<4>::run(a, begin, end); }
}  // namespace
extern const StepFn step_avx_kernel = run_avx;
}  // namespace furrow::simlink::bond_lanes
