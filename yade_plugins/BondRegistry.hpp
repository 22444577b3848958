// Process-wide bookkeeping shared by the plugin's classes (defined in BondFormation.cpp).
#pragma once
#include <crystal_bond/bond.hpp>
#include <lib/base/Math.hpp>

#include <string>
#include <vector>

namespace yade {
namespace aniso_bond {
	// Errors met inside the OpenMP interaction loop cannot be thrown there (an exception
	// leaving a parallel region terminates the process); they are queued here and raised
	// by AnisoBondGuard (and printed, so a scene without the guard does not fail silently).
	void                     recordError(const std::string& msg);
	std::vector<std::string> takeErrors();
	// Incremented whenever bonds are formed: tells the guard and the volumetric term to
	// rebuild what they derive from the bond set.
	long bondGeneration();
	void bumpBondGeneration();
} // namespace aniso_bond
class CubicCrystalMat;
class AnisoBondPhys;
namespace aniso_bond {
	// the core's material of a CubicCrystalMat, validated (used to form and re-form bonds)
	crystal_bond::BondMaterial coreMaterial(const CubicCrystalMat& m);
	// a formed core bond into the phys: reference state, stiffness, orientations at formation
	void storeBond(AnisoBondPhys& phys, const crystal_bond::BondState& bs, const Quaternionr& ori1, const Quaternionr& ori2);
} // namespace aniso_bond
} // namespace yade
