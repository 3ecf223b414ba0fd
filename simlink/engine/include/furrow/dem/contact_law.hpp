#pragma once
// The contact law the engine is built with: the pair, wall and mesh loops are templates over it,
// the neighbour list and the boundaries carry its History, the material table holds its Params,
// and set_contact, scenes and presets take its Params. A new law is one header beside
// linear_contact.hpp (docs/dem-model.md, "Adding a law") and this one line, with its #include.
#include "furrow/dem/cohesive_contact.hpp"

namespace furrow::simlink {

// The linear contact with its two optional parts, contact cohesion and rolling resistance (each
// off at zero, where it is the linear law to the bit).
using ContactLaw = CohesiveContactLaw;

}  // namespace furrow::simlink
