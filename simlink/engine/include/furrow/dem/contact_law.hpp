#pragma once
// The contact law the engine is built with: the pair, wall and mesh loops are templates over it,
// the neighbour list and the boundaries carry its History, the material table holds its Params,
// and set_contact, scenes and presets take its Params. A new law is one header beside
// linear_contact.hpp (docs/dem-model.md, "Adding a law") and this one line, with its #include.
#include "furrow/dem/linear_contact.hpp"

namespace furrow::simlink {

using ContactLaw = LinearContactLaw;

}  // namespace furrow::simlink
