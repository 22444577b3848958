// crystal_bond/hardening.hpp -- critical resolved shear stress against accumulated slip.
//
// Isotropic (Taylor) hardening: every slip system of a bond has the same critical resolved
// shear stress tau_c, a function of the accumulated slip Gamma = sum over steps and systems
// of |delta gamma| (dimensionless). Laws, named as in crystal plasticity:
//   perfect : tau_c = tau0
//   linear  : tau_c = tau0 + h0 Gamma
//   voce    : tau_c = tauSat - (tauSat - tau0) exp(-h0 Gamma / (tauSat - tau0))
//             (initial slope h0, saturation at tauSat; tauSat = tau0 is perfect plasticity)
// Stresses in Pa, Gamma dimensionless. Why isotropic: with one tau_c for all systems the
// slip increment of a return mapping is unique even where the FCC systems are linearly
// dependent (8 systems active in <001> tension), see slip.hpp. Latent hardening (a matrix
// q_ab) is not implemented: a documented extension.
#pragma once

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace crystal_bond {

enum class HardeningLaw { Perfect, Linear, Voce };

inline HardeningLaw parseHardeningLaw(const std::string& s)
{
	if (s == "perfect") return HardeningLaw::Perfect;
	if (s == "linear") return HardeningLaw::Linear;
	if (s == "voce") return HardeningLaw::Voce;
	throw std::invalid_argument("hardening law must be 'perfect', 'linear' or 'voce', got '" + s + "'");
}

struct Hardening {
	HardeningLaw law    = HardeningLaw::Perfect;
	double       tau0   = 0; // initial critical resolved shear stress [Pa], > 0
	double       h0     = 0; // initial hardening modulus d tau_c / d Gamma [Pa], >= 0
	double       tauSat = 0; // voce: saturation stress [Pa], >= tau0

	double tauC(double Gamma) const
	{
		switch (law) {
			case HardeningLaw::Linear: return tau0 + h0 * Gamma;
			case HardeningLaw::Voce: {
				const double span = tauSat - tau0;
				return span > 0 ? tauSat - span * std::exp(-h0 * Gamma / span) : tau0;
			}
			default: return tau0;
		}
	}
};

inline void validate(const Hardening& h, const std::string& who = "hardening")
{
	std::ostringstream msg;
	if (!(h.tau0 > 0) || !std::isfinite(h.tau0)) msg << who << ": tau0 must be finite and > 0 (got " << h.tau0 << " Pa)";
	else if (!(h.h0 >= 0) || !std::isfinite(h.h0)) msg << who << ": h0 must be finite and >= 0 (got " << h.h0 << " Pa)";
	else if (h.law == HardeningLaw::Voce && (!(h.tauSat >= h.tau0) || !std::isfinite(h.tauSat)))
		msg << who << ": voce hardening needs a finite tauSat >= tau0 (got tauSat " << h.tauSat << " Pa, tau0 " << h.tau0 << " Pa)";
	else return;
	throw std::invalid_argument(msg.str());
}

} // namespace crystal_bond
