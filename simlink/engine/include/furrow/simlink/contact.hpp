#pragma once
// The engine's contact and bond laws, each in its own header: linear_contact.hpp (the law the
// pair, wall and mesh loops are instantiated with, see World::ContactLaw) and parallel_bond.hpp.
// A new contact law is one header with an evaluator struct like LinearContactLaw, included here,
// and the one `using ContactLaw` line in world.hpp (docs/dem-model.md, "Adding a law").
#include "furrow/simlink/linear_contact.hpp"
#include "furrow/simlink/parallel_bond.hpp"
