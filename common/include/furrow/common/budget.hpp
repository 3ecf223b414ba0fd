#pragma once
// Sizes an input asks for, checked before anything is allocated or counted: a preset asking
// for 1e12 spheres, or a time step of 1e-300, is refused with an error that says what it
// would take, instead of allocating until the machine gives out or wrapping a step counter.
#include <cstdint>
#include <string>

namespace furrow {

// Bytes an input may make furrow allocate: FURROW_MEMORY_LIMIT if set (bytes, or with a K, M
// or G suffix), else the machine's physical memory.
std::uint64_t memory_budget_bytes();

// Throws furrow::Error "<where>: <count> <what> would need 1.2 TiB (at <bytes_each> bytes
// each); this machine allows 24 GiB (FURROW_MEMORY_LIMIT)" when count x bytes_each is over
// the budget or not finite. Takes doubles so that the product cannot overflow on the way.
void check_allocation(const std::string& where, const std::string& what, double count, double bytes_each);

// A count derived from a ratio (steps = duration / time step): returns `ratio`, for the
// caller to round as it does, or throws furrow::Error naming `where` and `what` unless it is
// finite and within [0, max] (so the rounding into an integer cannot overflow).
double checked_count(double ratio, double max, const std::string& where, const std::string& what);

// Human sizes for messages: "512 B", "3.2 MiB", "1.1 TiB".
std::string format_bytes(double bytes);

}  // namespace furrow
