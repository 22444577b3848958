// crystal_bond/state.hpp -- the one schema of a bond's state (issue 8, "Structure").
//
// Everything an engine keeps per bond is declared once, in the table below: the part fixed
// at formation (stiffness, geometry, slip parameters, the grains' orientations) and the part
// that evolves (particle rotations since formation, plastic displacement, accumulated slip).
// From the table are generated:
//   * the members of BondRecord (a BondState plus the slip and rotation fields), which
//     formBond() and evaluate() accept (templates over the bond type);
//   * the offsets of each field in a flat array of doubles (history::offset::<name>) and the
//     total size (history::kDoubles), for engines that keep per-contact state as plain
//     numbers (LIGGGHTS contact history);
//   * pack/unpack between a BondRecord and that array (a plain copy: bit for bit);
//   * the names of the values (history::valueName(k): "<name>" or "<name><component>"), used
//     for the LIGGGHTS history value names; scripts/crosscheck.py parses this table for its
//     column indices.
// A layout slot (offset 0, kLayoutVersion, written at formation) lets an engine refuse a
// bond packed by another layout with a clear error (e.g. from an old restart file).
// Columns: name, number of doubles, Fixed (set at formation) / Evolving, group (Force: what
// every bond needs; Slip: what only a slipping scene stores, d_p included: zero without
// slip; Failure: breakage, plastic bending/twisting, the contact spring of a broken or
// unbonded pair and re-forming, stored only by a scene that has strengths, re-forming or
// contacts; Creep: the state of the time-dependent law of crystal_bond/creep.hpp, stored
// only by a scene with creep parameters), doc. The groups are contiguous blocks in the order
// Force, Slip, Failure, Creep (checked), so an engine may store any leading subset or, with
// the *At functions below, each block where it likes (LIGGGHTS: Force, then Slip if some
// material slips or creeps, then Failure if needed, then Creep if needed: 33, 52, 50 or 69
// history values, 60 or 77 with creep).
#pragma once

#include "bond.hpp"
#include "bond_slip.hpp"
#include "slip_pending.hpp" // bondSlipStepGlobal
#include "failure.hpp"

#include <type_traits>

#include <array>
#include <string>

// clang-format off
#define CRYSTAL_BOND_STATE_FIELDS(X) \
	X(layout,           1, Fixed,    Force, "layout version of this table (kLayoutVersion), written at formation") \
	X(stiffness,        9, Fixed,    Force, "bond stiffness K [N/m], row-major, global frame at formation") \
	X(armA,             3, Fixed,    Force, "c0 - x_a at formation [m]") \
	X(armB,             3, Fixed,    Force, "c0 - x_b at formation [m]") \
	X(normal0,          3, Fixed,    Force, "branch unit vector a -> b at formation") \
	X(kBend,            1, Fixed,    Force, "bending stiffness [N m/rad]") \
	X(kTwist,           1, Fixed,    Force, "twisting stiffness [N m/rad]") \
	X(length0,          1, Fixed,    Force, "bond length L_b (centre distance at formation) [m]") \
	X(area,             1, Fixed,    Force, "bond cross-section A_b [m^2]") \
	X(rotA,             4, Evolving, Force, "D_a: rotation of particle a since formation, w x y z") \
	X(rotB,             4, Evolving, Force, "D_b: rotation of particle b since formation, w x y z") \
	X(plasticDisp,      3, Evolving, Slip,  "plastic displacement d_p, bond reference frame [m]") \
	X(hardeningLaw,     1, Fixed,    Slip,  "0 perfect, 1 linear, 2 voce (crystal_bond::HardeningLaw)") \
	X(tau0,             1, Fixed,    Slip,  "initial critical resolved shear stress [Pa]; 0: the bond does not slip") \
	X(h0,               1, Fixed,    Slip,  "initial hardening modulus [Pa]") \
	X(tauSat,           1, Fixed,    Slip,  "voce saturation stress [Pa]") \
	X(crystalConstants, 3, Fixed,    Slip,  "C11, C12, C44 [Pa]: local moduli of the slip return mapping") \
	X(grainA,           4, Fixed,    Slip,  "crystal orientation (crystal -> global) of grain a at formation, w x y z") \
	X(grainB,           4, Fixed,    Slip,  "crystal orientation of grain b at formation, w x y z") \
	X(slipGamma,        1, Evolving, Slip,  "accumulated slip Gamma = sum |delta gamma| (dimensionless)") \
	X(strengths,        3, Fixed,    Failure, "tensile, bending, twisting strength [Pa] (mean of the two materials; 0: mode off)") \
	X(rotationLimit,    1, Fixed,    Failure, "accumulated plastic rotation at breakage [rad]; 0: never") \
	X(plasticRot,       3, Evolving, Failure, "plastic relative rotation psi_p, bond reference frame [rad]") \
	X(plasticRotAcc,    1, Evolving, Failure, "accumulated plastic rotation sum |delta psi_p| [rad]") \
	X(failureMode,      1, Evolving, Failure, "0 intact, 1 tension, 2 bending, 3 twisting (crystal_bond::BondMode)") \
	X(contactShear,     3, Evolving, Failure, "tangential force of the contact law on b (global frame) [N]: broken or unbonded pairs") \
	X(reformDistance,   1, Fixed,    Failure, "re-forming distance, a fraction of the bond radius; 0: never") \
	X(plasticDisp0,     3, Evolving, Failure, "d_p carried over at the last (re-)formation [m]") \
	X(reformCount,      1, Evolving, Failure, "how many times the bond was re-formed") \
	X(creepDisp,        3, Evolving, Creep, "inelastic displacement from creep slip, bond reference frame [m] (included in plasticDisp)") \
	X(viscousDisp,      3, Evolving, Creep, "displacement of the Maxwell dashpot, bond reference frame [m] (included in plasticDisp)") \
	X(creepS,           1, Evolving, Creep, "slip resistance s of the creep law [Pa]; 0: not started (taken as s0)") \
	X(creepGamma,       1, Evolving, Creep, "accumulated creep slip (dimensionless)")
// clang-format on

namespace crystal_bond {

// 1: the 30-double layout before issue 8 (no slot; restart files of that layout have 32
// history values per pair in LIGGGHTS). 2: Force + Slip (50 doubles). 3: + the Failure block
// (67 doubles). 4: this table (+ the Creep block of issue 10, 75 doubles; the offsets of the
// other blocks are those of layout 3).
constexpr double kLayoutVersion = 4;

// A BondState plus everything else of the table (member names = field names).
struct BondRecord : BondState {
	double layout           = kLayoutVersion;
	double hardeningLaw     = 0;
	double tau0             = 0;
	double h0               = 0;
	double tauSat           = 0;
	Vec3   crystalConstants = Vec3::Zero();
	Quat   grainA           = Quat::Identity();
	Quat   grainB           = Quat::Identity();
	Quat   rotA             = Quat::Identity();
	Quat   rotB             = Quat::Identity();
	Vec3   plasticDisp      = Vec3::Zero(); // evaluate() subtracts it (plasticDisplacement())
	double slipGamma        = 0;
	Vec3   strengths        = Vec3::Zero(); // tensile, bending, twisting [Pa]
	double rotationLimit    = 0;
	Vec3   plasticRot       = Vec3::Zero(); // evaluate() subtracts it (plasticRotation())
	double plasticRotAcc    = 0;
	double failureMode      = 0;
	Vec3   contactShear     = Vec3::Zero();
	double reformDistance   = 0;
	Vec3   plasticDisp0     = Vec3::Zero();
	double reformCount      = 0;
	Vec3   creepDisp        = Vec3::Zero(); // creep state (issue 10): crystal_bond::CreepBondState in the table
	Vec3   viscousDisp      = Vec3::Zero();
	double creepS           = 0;
	double creepGamma       = 0;

	bool slips() const { return tau0 > 0; }
	FailureParams failureParams() const
	{
		FailureParams p;
		p.tensileStrength  = strengths[0];
		p.bendingStrength  = strengths[1];
		p.twistingStrength = strengths[2];
		p.rotationLimit    = rotationLimit;
		return p;
	}
	Hardening hardening() const
	{
		Hardening h;
		h.law    = static_cast<HardeningLaw>(static_cast<int>(hardeningLaw));
		h.tau0   = tau0;
		h.h0     = h0;
		h.tauSat = tauSat;
		return h;
	}
};

namespace history {

enum Lifetime { Fixed, Evolving };
enum Group { Force, Slip, Failure, Creep };

namespace offset {
	enum : int {
#define CRYSTAL_BOND_X(name, n, life, group, doc) name, name##_last_ = name + (n)-1,
		CRYSTAL_BOND_STATE_FIELDS(CRYSTAL_BOND_X)
#undef CRYSTAL_BOND_X
		end_
	};
}
constexpr int kDoubles = offset::end_;
// the Force fields form the leading block [0, kForceDoubles), then Slip, then Failure
constexpr int kForceDoubles = offset::plasticDisp;
constexpr int kSlipDoubles    = offset::strengths - offset::plasticDisp;
constexpr int kFailureDoubles = offset::creepDisp - offset::strengths;
constexpr int kCreepDoubles   = offset::end_ - offset::creepDisp;
// first offset and size of each group's block
constexpr int groupBegin(Group g) { return g == Force ? 0 : g == Slip ? offset::plasticDisp : g == Failure ? offset::strengths : offset::creepDisp; }
constexpr int groupSize(Group g) { return g == Force ? kForceDoubles : g == Slip ? kSlipDoubles : g == Failure ? kFailureDoubles : kCreepDoubles; }

struct Field {
	const char* name;
	int         n;
	Lifetime    lifetime;
	Group       group;
	const char* doc;
	int         offset;
};

#define CRYSTAL_BOND_X(name, n, life, group, doc) +1
constexpr int kFields = 0 CRYSTAL_BOND_STATE_FIELDS(CRYSTAL_BOND_X);
#undef CRYSTAL_BOND_X

inline const std::array<Field, kFields>& fields()
{
#define CRYSTAL_BOND_X(name, n, life, group, doc) Field{ #name, n, life, group, doc, offset::name },
	static const std::array<Field, kFields> f = { { CRYSTAL_BOND_STATE_FIELDS(CRYSTAL_BOND_X) } };
#undef CRYSTAL_BOND_X
	return f;
}

namespace detail {
	constexpr bool forceBlockLeads()
	{
		bool ok = true;
#define CRYSTAL_BOND_X(name, n, life, group, doc) \
	if (offset::name < groupBegin(group) || offset::name + (n) > groupBegin(group) + groupSize(group)) ok = false;
		CRYSTAL_BOND_STATE_FIELDS(CRYSTAL_BOND_X)
#undef CRYSTAL_BOND_X
		return ok;
	}
} // namespace detail
static_assert(detail::forceBlockLeads(), "state table: the groups must be contiguous blocks in the order Force, Slip, Failure, Creep "
                                         "(plasticDisp first of Slip, strengths first of Failure, creepDisp first of Creep)");

// name of value k of the array: the field name, with the component index when n > 1
inline std::string valueName(int k)
{
	for (const Field& f : fields())
		if (k >= f.offset && k < f.offset + f.n) return f.n == 1 ? std::string(f.name) : std::string(f.name) + std::to_string(k - f.offset);
	return "";
}

namespace detail {
	template <class T> struct Width;
	template <> struct Width<double> { static constexpr int width = 1; };
	template <> struct Width<Vec3> { static constexpr int width = 3; };
	template <> struct Width<Quat> { static constexpr int width = 4; };
	template <> struct Width<Mat3> { static constexpr int width = 9; };

	inline void put(double v, double* h) { h[0] = v; }
	inline void put(const Vec3& v, double* h) { h[0] = v[0]; h[1] = v[1]; h[2] = v[2]; }
	inline void put(const Quat& q, double* h) { h[0] = q.w(); h[1] = q.x(); h[2] = q.y(); h[3] = q.z(); }
	inline void put(const Mat3& m, double* h)
	{
		for (int r = 0; r < 3; ++r)
			for (int c = 0; c < 3; ++c) h[3 * r + c] = m(r, c);
	}
	inline void get(const double* h, double& v) { v = h[0]; }
	inline void get(const double* h, Vec3& v) { v = Vec3(h[0], h[1], h[2]); }
	inline void get(const double* h, Quat& q) { q = Quat(h[0], h[1], h[2], h[3]); }
	inline void get(const double* h, Mat3& m)
	{
		for (int r = 0; r < 3; ++r)
			for (int c = 0; c < 3; ++c) m(r, c) = h[3 * r + c];
	}
} // namespace detail

// the whole record <-> h[0 .. kDoubles-1]
inline void pack(const BondRecord& r, double* h)
{
#define CRYSTAL_BOND_X(name, n, life, group, doc)                                                                   \
	static_assert(detail::Width<std::decay_t<decltype(r.name)>>::width == (n), "state table: width of " #name); \
	detail::put(r.name, h + offset::name);
	CRYSTAL_BOND_STATE_FIELDS(CRYSTAL_BOND_X)
#undef CRYSTAL_BOND_X
}

inline void unpack(const double* h, BondRecord& r)
{
#define CRYSTAL_BOND_X(name, n, life, group, doc) detail::get(h + offset::name, r.name);
	CRYSTAL_BOND_STATE_FIELDS(CRYSTAL_BOND_X)
#undef CRYSTAL_BOND_X
}

// only the fields of one group (Force: what a force evaluation of a bond without slip reads)
template <Group G>
inline void unpackGroup(const double* h, BondRecord& r)
{
#define CRYSTAL_BOND_X(name, n, life, group, doc) \
	if constexpr (group == G) detail::get(h + offset::name, r.name);
	CRYSTAL_BOND_STATE_FIELDS(CRYSTAL_BOND_X)
#undef CRYSTAL_BOND_X
}

// the fields of one group and lifetime (e.g. <Force, Fixed>: what a force evaluation reads
// besides the rotations, which an engine may keep in locals)
template <Group G, Lifetime L>
inline void unpackGroup(const double* h, BondRecord& r)
{
#define CRYSTAL_BOND_X(name, n, life, group, doc) \
	if constexpr (group == G && life == L) detail::get(h + offset::name, r.name);
	CRYSTAL_BOND_STATE_FIELDS(CRYSTAL_BOND_X)
#undef CRYSTAL_BOND_X
}

// the fields of group G to/from its block stored at hb (hb[0] = the group's first value),
// wherever the engine keeps that block
template <Group G>
inline void unpackGroupAt(const double* hb, BondRecord& r)
{
#define CRYSTAL_BOND_X(name, n, life, group, doc) \
	if constexpr (group == G) detail::get(hb + (offset::name - groupBegin(G)), r.name);
	CRYSTAL_BOND_STATE_FIELDS(CRYSTAL_BOND_X)
#undef CRYSTAL_BOND_X
}

template <Group G>
inline void packGroupAt(const BondRecord& r, double* hb)
{
#define CRYSTAL_BOND_X(name, n, life, group, doc) \
	if constexpr (group == G) detail::put(r.name, hb + (offset::name - groupBegin(G)));
	CRYSTAL_BOND_STATE_FIELDS(CRYSTAL_BOND_X)
#undef CRYSTAL_BOND_X
}

template <Group G>
inline void packGroup(const BondRecord& r, double* h)
{
#define CRYSTAL_BOND_X(name, n, life, group, doc) \
	if constexpr (group == G) detail::put(r.name, h + offset::name);
	CRYSTAL_BOND_STATE_FIELDS(CRYSTAL_BOND_X)
#undef CRYSTAL_BOND_X
}

} // namespace history

// Slip parameters of a bond from its two materials, as YADE's bond formation sets them
// (yade_plugins/BondFormation.cpp): no slip unless both have tau0 > 0; then the same
// hardening law is required and tau0, h0, tauSat and the crystal constants are the means.
// cA, cB: the crystal constants of each material (its contact-level C when none given).
inline void setSlipParameters(BondRecord& r, const Hardening& hA, const Hardening& hB, const CubicConstants& cA, const CubicConstants& cB,
                              const Quat& Qa, const Quat& Qb)
{
	r.grainA = Qa;
	r.grainB = Qb;
	if (!(hA.tau0 > 0 && hB.tau0 > 0)) {
		r.tau0 = r.h0 = r.tauSat = r.hardeningLaw = 0;
		r.crystalConstants.setZero();
		return;
	}
	if (hA.law != hB.law) throw std::invalid_argument("the two materials of a slipping bond need the same hardening law");
	r.hardeningLaw     = static_cast<int>(hA.law);
	r.tau0             = 0.5 * (hA.tau0 + hB.tau0);
	r.h0               = 0.5 * (hA.h0 + hB.h0);
	r.tauSat           = 0.5 * (hA.tauSat + hB.tauSat);
	r.crystalConstants = 0.5 * (Vec3(cA.C11, cA.C12, cA.C44) + Vec3(cB.C11, cB.C12, cB.C44));
}

// Failure and re-forming parameters of a bond from its two materials, as YADE's bond
// formation sets them (yade_plugins/BondFormation.cpp): the means of the two materials'
// strengths, rotation limits and re-forming distances; the failure state starts intact.
inline void setFailureParameters(BondRecord& r, const FailureParams& a, const FailureParams& b, double reformA, double reformB)
{
	r.strengths      = 0.5 * Vec3(a.tensileStrength + b.tensileStrength, a.bendingStrength + b.bendingStrength, a.twistingStrength + b.twistingStrength);
	r.rotationLimit  = 0.5 * (a.rotationLimit + b.rotationLimit);
	r.reformDistance = 0.5 * (reformA + reformB);
	r.plasticRot.setZero();
	r.plasticRotAcc = r.failureMode = r.reformCount = 0;
	r.contactShear.setZero();
	r.plasticDisp0.setZero();
}

// The failure step of a bond record (failure.hpp's failureStep on the record's plastic
// rotation and mode) after its Full elastic response resp; returns the mode.
inline BondMode failureStep(BondRecord& r, BondResponse& resp)
{
	FailureState   st{ r.plasticRot, r.plasticRotAcc, static_cast<BondMode>(static_cast<int>(r.failureMode)) };
	const BondMode m = failureStep(r, st, r.failureParams(), resp);
	r.plasticRot     = st.plasticRot;
	r.plasticRotAcc  = st.plasticRotAcc;
	r.failureMode    = static_cast<int>(m);
	return m;
}

// Re-forming (reform.hpp): the bond has slipped farther than reformDistance bond radii since
// its last (re-)formation.
inline bool needsReform(const BondRecord& r)
{
	return r.reformDistance > 0 && (r.plasticDisp - r.plasticDisp0).norm() > r.reformDistance * std::sqrt(r.area / M_PI);
}

// Replace the bond by nb, formed at the current geometry with the particles' current crystal
// orientations Qa, Qb, carrying the old bond's force and moment on b (carryOver); the slip and
// failure parameters, the accumulated slip and plastic rotation (hardening) are inherited,
// the rotations since formation restart at the identity. YADE's AnisoBondSlip does the same.
inline void reform(BondRecord& r, const BondState& nb, const Quat& Qa, const Quat& Qb, const Vec3& forceOnB, const Vec3& momentOnB)
{
	static_cast<BondState&>(r) = nb;
	r.grainA                   = Qa;
	r.grainB                   = Qb;
	r.rotA = r.rotB = Quat::Identity();
	carryOver(nb, forceOnB, momentOnB, r.plasticDisp, r.plasticRot);
	r.plasticDisp0 = r.plasticDisp;
	r.reformCount += 1;
}

// One slip step of a bond whose particles' Love-Weber stresses (global frame) have the mean
// sigmaMean, with R the bond's current mid-rotation: local stress R^T sigma R, then the core's
// bondSlipStep (bond_slip.hpp, the recipe YADE's AnisoBondSlip runs too) with the grains'
// orientations at formation, the bond's crystal constants and hardening, branch
// l0 = armA - armB. Updates plasticDisp and slipGamma. A one-grain bond (bond_slip.hpp
// oneGrainBond, the test bondSlipStep makes) goes straight to the crystal frame, (R Qa)^T sigma (R Qa), one
// rotation instead of two (the same to round-off).
// Flattened (the LIGGGHTS slip step; its rare paths stay out of line, slip.hpp CRYSTAL_BOND_COLD):
// at LIGGGHTS' -O2 the small Eigen pieces of the projection were calls (perf: 29 % of a
// slipping step).
CRYSTAL_BOND_FLATTEN inline SlipProjection slipStep(BondRecord& r, const Mat3& sigmaMean, const Mat3& R)
{
	const Hardening h = r.hardening();
	// far below the strength on every system (frame-free bound, slip.hpp): nothing to do
	if (belowAnySchmidLimit(sigmaMean, h.tauC(r.slipGamma))) return SlipProjection{};
	const CubicConstants cc{ r.crystalConstants[0], r.crystalConstants[1], r.crystalConstants[2] };
	SlipBondState        st{ r.plasticDisp, r.slipGamma };
	const Vec3           l0 = r.armA - r.armB;
	const Mat3           Qa = r.grainA.toRotationMatrix(), Qb = r.grainB.toRotationMatrix();
	// bondSlipStep's two branches, the one-grain one with its stress rotated in one step
	const SlipProjection p  = bondSlipStepGlobal(st, sigmaMean, R, Qa, Qb, oneGrainBond(Qa, Qb), cc, h, l0);
	r.plasticDisp           = st.plasticDisp;
	r.slipGamma             = st.Gamma;
	return p;
}

} // namespace crystal_bond

namespace crystal_bond {

// The fused slip step (LIGGGHTS `slip_fused yes`, docs/liggghts.md "Fused slip step"): the step
// of slipStep(BondRecord&) above, bit for bit, run on the bond's packed state where the engine
// keeps it (hc: the state table's values at history::offset, as in the contact history), without
// unpacking it into a record, with a small per-bond cache next to it (fc, fusedslip::kDoubles
// values): whether the bond lies in one grain, and that grain's orientation matrix, made at the
// bond's first slip step from grainA, grainB (the bits toRotationMatrix gives, so the same
// numbers as computing them every step) and valid while the grains stay (the engine zeroes the
// cache where it writes the Slip block: formation, re-forming, a new neighbour bond); and the
// set the bond's last plastic step was accepted on (slip.hpp detail::setKey), the warm start of
// its next projection when warmStart (results: the projection, to round-off; not bit for bit
// against the cold start, which may accept another of the equivalent sets at a degenerate
// vertex).
namespace fusedslip {
	enum : int { set = 0, grain = 1, Qa = 2, kDoubles = 11 }; // grain: 0 not made yet, 1 one grain, -1 grain boundary
}

CRYSTAL_BOND_FLATTEN inline SlipProjection slipStepPacked(double* hc, double* fc, const Mat3& sigmaMean, const Mat3& R, bool warmStart)
{
	namespace o = history::offset;
	Hardening h; // r.hardening()
	h.law    = static_cast<HardeningLaw>(static_cast<int>(hc[o::hardeningLaw]));
	h.tau0   = hc[o::tau0];
	h.h0     = hc[o::h0];
	h.tauSat = hc[o::tauSat];
	if (belowAnySchmidLimit(sigmaMean, h.tauC(hc[o::slipGamma]))) return SlipProjection{};
	const CubicConstants cc{ hc[o::crystalConstants], hc[o::crystalConstants + 1], hc[o::crystalConstants + 2] };
	SlipBondState        st{ Vec3(hc[o::plasticDisp], hc[o::plasticDisp + 1], hc[o::plasticDisp + 2]), hc[o::slipGamma] };
	const Vec3           l0 = Vec3(hc[o::armA], hc[o::armA + 1], hc[o::armA + 2]) - Vec3(hc[o::armB], hc[o::armB + 1], hc[o::armB + 2]);
	const Quat           qa(hc[o::grainA], hc[o::grainA + 1], hc[o::grainA + 2], hc[o::grainA + 3]);
	const Quat           qb(hc[o::grainB], hc[o::grainB + 1], hc[o::grainB + 2], hc[o::grainB + 3]);
	Mat3                 Qa;
	if (fc[fusedslip::grain] == 0) { // first slip step of this bond (or its grains changed)
		Qa = qa.toRotationMatrix();
		fc[fusedslip::grain] = oneGrainBond(Qa, qb.toRotationMatrix()) ? 1 : -1;
		history::detail::put(Qa, fc + fusedslip::Qa);
	} else
		history::detail::get(fc + fusedslip::Qa, Qa);
	const uint64_t       warm = warmStart ? static_cast<uint64_t>(fc[fusedslip::set]) : 0;
	const bool           one  = fc[fusedslip::grain] > 0;
	Mat3                 Qb; // read by a grain-boundary bond only
	if (!one) Qb = qb.toRotationMatrix();
	const SlipProjection p = bondSlipStepGlobal(st, sigmaMean, R, Qa, Qb, one, cc, h, l0, warm);
	history::detail::put(st.plasticDisp, hc + o::plasticDisp);
	hc[o::slipGamma] = st.Gamma;
	if (warmStart && !p.elastic) fc[fusedslip::set] = static_cast<double>(p.set);
	return p;
}

} // namespace crystal_bond
