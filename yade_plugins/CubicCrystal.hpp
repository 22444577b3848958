// YADE adapter of the anisotropic crystal bond. All physics lives in crystal_bond/ (the
// engine-neutral core); these classes only move data between YADE and the core.
//
//   CubicCrystalMat                            material: contact-level C11, C12, C44, formulation
//   AnisoBondPhys                              one bond: stiffness tensor, reference state, forces
//   Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys   forms bonds (bondNow / bondOnNewContacts)
//   Law2_ScGeom6D_AnisoBondPhys_AnisoBond      elastic force and moments of formed bonds
//   AnisoBondVolumetric                        optional many-body volumetric term (Cauchy pressure)
//   AnisoBondGuard                             serial checks: errors raised inside the parallel
//                                              interaction loop, critical time step, NaN forces
#pragma once

#include <crystal_bond/bond.hpp>
#include <crystal_bond/bond_slip.hpp>
#include <crystal_bond/contact.hpp>
#include <crystal_bond/energy.hpp>
#include <crystal_bond/failure.hpp>
#include <crystal_bond/volumetric.hpp>

#include <core/GlobalEngine.hpp>
#include <core/Scene.hpp>
#include <core/Material.hpp>
#include <core/Dispatching.hpp>
#include <pkg/common/NormShearPhys.hpp>
#include <pkg/dem/ScGeom.hpp>

namespace crystal_bond {
struct FrequencySite; // crystal_bond/timestep.hpp (included by Engines.cpp only)
}

namespace yade {

// --- fused slip step (AnisoBondSlip.fused; FusedSlip.hpp, docs/theory.md "In the engines: the order of a step") ---
class AnisoPlasticBondPhys;
namespace aniso_bond {
	struct PendingSlip;      // the slip steps AnisoBondSlip left to the law's next force pass (FusedSlip.hpp)
	bool   fusedSlipDefault(); // AnisoBondSlip.fused's default: true, false with CRYSTAL_DEM_SLIP_FUSED=0 in the environment (Engines.cpp)
	// what a bond's slip step reads that changes only when the bond forms or re-forms (both bump
	// the bond generation): AnisoBondSlip keeps it per bond, in its slip table, which the fused
	// law reads too (aniso_bond::slipConstants, Engines.cpp, computes it from the phys). What a
	// one-grain bond's slip step reads comes first (four cache lines), Qb and d_p0 last.
	struct SlipConstants {
		Matrix3r                     Qa;     // crystal frame of grain a at formation, invOriA0^-1
		Quaternionr                  invOriA0, invOriB0;
		Vector3r                     l0;     // armA - armB
		crystal_bond::CubicConstants cc;
		crystal_bond::Hardening      h;
		Real                         reformLimit; // reformDistance * bond radius; 0: never re-forms
		bool                         oneGrain;    // crystal_bond::oneGrainBond(Qa, Qb), decided once
		Matrix3r                     Qb;          // grain b's frame, invOriB0^-1
		Vector3r                     plasticDisp0;
	};
	// --- per-bond slip table (docs/performance.md "YADE slip: the slip table") ---
	// A bond that can slip, in AnisoBondSlip's bond order (its record index, the phys'
	// slipIndex): the law's Love-Weber dipole of the bond, written by the law's pass right
	// after the force (stores only: whether the entry is the bond's is decided from the phys'
	// slipTableId, in cache then), and read by the engine's sum in its order, one cache line
	// after the other, instead of touching every bond's phys a second time.
	struct alignas(64) LawDipole {
		Real d[6];      // D_b = -sym(f (x) l): xx, yy, zz, xy, xz, yz (exactly symmetric)
		long iter = -1; // scene->iter of d; any other value: not this step's
	};
	// What the engine shares with the law: the dipoles and the slip constants of every record
	// (the engine's slip loop reads the constants here in its order; the fused law rebuilds them
	// from the phys it has in cache: reading this table there cost two to three cache misses
	// per bond, more than the conversions, docs/performance.md "YADE slip: the slip table").
	struct SlipTable {
		long                       id; // unique in the process: a phys' slipTableId from another table never matches
		std::vector<LawDipole>     dip;
		std::vector<SlipConstants> c;
		SlipTable()
		{
			static long next = 0; // tables are made by serial engine code only
			id = ++next;
		}
		// the entry of a bond with slipTableId tag and slipIndex k, or nullptr (not in this table)
		LawDipole* entry(long tag, long k) { return (tag == id && k >= 0 && k < (long)dip.size()) ? &dip[k] : nullptr; }
	};
	// --- end per-bond slip table ---
}
// --- end fused slip step ---

class CubicCrystalMat : public Material {
public:
	void postLoad(CubicCrystalMat&); // validates, so bad constants fail at construction
	virtual ~CubicCrystalMat() {};
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR(CubicCrystalMat,Material,"Cubic single-crystal material for bonded spheres. Each sphere is a meso-scale domain of one crystal whose orientation (crystal -> global) is the body's :yref:`State.ori` at the moment a bond forms. The constants are *contact-level* constants $C^*$ (they are not the assembly's constants; see calibration/). Bonds are formed by :yref:`Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys` and act through :yref:`Law2_ScGeom6D_AnisoBondPhys_AnisoBond`. Invalid constants (not finite, or violating C44>0, C11-C12>0, C11+2C12>0) and a density that is not finite and > 0 raise ValueError at construction (and again when a bond forms, for values changed later).",
		((Real,C11,221e9,Attr::triggerPostLoad,"contact-level C11* [Pa]; in the emergent formulation the normal modulus scale"))
		((Real,C12,145e9,Attr::triggerPostLoad,"contact-level C12* [Pa]; used by the imposed formulation only"))
		((Real,C44,102e9,Attr::triggerPostLoad,"contact-level C44* [Pa]; in the emergent formulation the shear modulus scale"))
		((string,formulation,"imposed",Attr::triggerPostLoad,"'imposed' (full 3x3 Christoffel tensor of C* along the bond) or 'emergent' (scalar normal/shear moduli shaped by spheroids along <111> and <100>)"))
		((Real,aspectN,1.0,Attr::triggerPostLoad,"emergent: aspect ratio of the four unit-volume normal-stiffness spheroids along <111> (1 = isotropic)"))
		((Real,aspectS,1.0,Attr::triggerPostLoad,"emergent: aspect ratio of the three unit-volume shear-stiffness spheroids along <100> (1 = isotropic)"))
		((Real,bendingFactor,1.0,Attr::triggerPostLoad,"bending stiffness relative to an Euler-Bernoulli bar of the bond's section (k_axial R^2/4)"))
		((Real,twistingFactor,1.0,Attr::triggerPostLoad,"twisting stiffness relative to a circular shaft of the bond's section (k_shear R^2/2)"))
		((Real,tau0,0,Attr::triggerPostLoad,"critical resolved shear stress for slip on the 12 {111}<110> systems [Pa]; 0 = the bonds do not slip (nothing is computed for slip); slip needs :yref:`AnisoBondSlip` in O.engines"))
		((string,hardening,"perfect",Attr::triggerPostLoad,"hardening of the critical resolved shear stress with the accumulated slip Gamma: 'perfect' (tau0), 'linear' (tau0 + h0 Gamma) or 'voce' (tauSat - (tauSat - tau0) exp(-h0 Gamma/(tauSat - tau0)))"))
		((Real,h0,0,Attr::triggerPostLoad,"initial hardening modulus d tau_c / d Gamma [Pa] (>= 0)"))
		((Real,tauSat,0,Attr::triggerPostLoad,"voce hardening: saturation critical resolved shear stress [Pa] (>= tau0)"))
		((Vector3r,crystalConstants,Vector3r::Zero(),Attr::triggerPostLoad,"C11, C12, C44 [Pa] of the single crystal the bonds represent (the calibration target): the local elastic moduli of the slip return mapping. Zero: use the contact-level C11, C12, C44"))
		((Real,tensileStrength,0,Attr::triggerPostLoad,"normal tensile traction at which a bond breaks for good (a crack) [Pa]; 0 = never"))
		((Real,bendingStrength,0,Attr::triggerPostLoad,"outer-fibre bending stress at which bending turns plastic, yield moment sigma pi R^3/4 [Pa]; 0 = elastic"))
		((Real,twistingStrength,0,Attr::triggerPostLoad,"outer-fibre shear stress at which twisting turns plastic, yield moment tau pi R^3/2 [Pa]; 0 = elastic"))
		((Real,rotationLimit,0,Attr::triggerPostLoad,"accumulated plastic rotation (bending + twisting) at which a bond breaks [rad]; 0 = never"))
		((Real,friction,0.5,Attr::triggerPostLoad,"Coulomb friction coefficient of contacts between unbonded or broken pairs (a modelling default, not measured data)"))
		((Real,reformDistance,0,Attr::triggerPostLoad,"a slipping bond is re-formed at the current positions when its plastic displacement exceeds this fraction of the bond radius (force and moment carried over, hardening inherited); 0 = never"))
		// polycrystals (issue 9): grain-boundary bonds
		((string,grainBoundaryRule,"series",Attr::triggerPostLoad,"how a bond between two grains (different orientations) combines their modulus tensors Ta, Tb (length fractions f1 = R1/(R1+R2), f2): 'series' (two bars in series, T = [f1 Ta^-1 + f2 Tb^-1]^-1), 'voigt' (one bar under one strain, T = f1 Ta + f2 Tb), 'hill' (the mean of the two) or 'dominant' (the tensor of the grain owning the longer part, i.e. of the larger sphere; equal radii: voigt); measured on polycrystals in docs/validation.md, 'Polycrystal elasticity'. Both materials of a bond must agree"))
		((Real,grainBoundaryStrength,1.0,Attr::triggerPostLoad,"factor on the strengths of bonds between two grains (misorientation above 1e-6 rad): tau0 and tauSat of slip, tensile, bending and twisting strengths (mean of the two materials'); 1 = a boundary as strong as the grains (finite, > 0)"))
		,
		createIndex(); density = 8400;
	);
	// clang-format on
	REGISTER_CLASS_INDEX(CubicCrystalMat, Material);
};
REGISTER_SERIALIZABLE(CubicCrystalMat);

class AnisoBondPhys : public NormShearPhys {
public:
	virtual ~AnisoBondPhys() = default;
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR(AnisoBondPhys,NormShearPhys,"Anisotropic elastic bond between two :yref:`CubicCrystalMat` spheres. Forces are computed by the engine-neutral core from the relative displacement of the two material points that coincided at the contact point when the bond formed, in a frame rotating with the mean rotation of the particles (objective at any rotation). :yref:`NormPhys.kn` and :yref:`NormShearPhys.ks` hold the axial and mean shear stiffness for tools that expect them; the law uses the full :yref:`stiffness<AnisoBondPhys.stiffness>`.",
		((bool,bonded,false,Attr::readonly,"whether the bond exists (an unbonded contact carries no force in this elastic law)"))
		((Matrix3r,stiffness,Matrix3r::Zero(),Attr::readonly,"bond stiffness tensor K [N/m], global frame at formation: force on body 2 = -R K R^T d"))
		((Vector3r,armA,Vector3r::Zero(),Attr::readonly,"contact point minus centre of body 1 at formation (global frame then)"))
		((Vector3r,armB,Vector3r::Zero(),Attr::readonly,"contact point minus centre of body 2 at formation"))
		((Vector3r,normal0,Vector3r::UnitX(),Attr::readonly,"bond axis (unit branch vector 1->2) at formation"))
		((Quaternionr,invOriA0,Quaternionr::Identity(),Attr::readonly,"inverse orientation of body 1 at formation"))
		((Quaternionr,invOriB0,Quaternionr::Identity(),Attr::readonly,"inverse orientation of body 2 at formation"))
		((Real,kBend,0,Attr::readonly,"bending stiffness [N m/rad]"))
		((Real,kTwist,0,Attr::readonly,"twisting stiffness [N m/rad]"))
		((Real,length0,0,Attr::readonly,"bond length L_b (centre distance at formation) [m]"))
		((Real,area,0,Attr::readonly,"bond cross-section A_b [m^2]"))
		((Vector3r,moment,Vector3r::Zero(),Attr::readonly,"bending+twisting moment on body 2 [N m] (body 1 gets the opposite)"))
		((bool,broken,false,Attr::readonly,"the bond broke (it is never re-formed; the pair interacts by contact)"))
		((Real,friction,0,Attr::readonly,"Coulomb coefficient of the contact law (the smaller of the two materials')"))
		((Vector3r,contactShear,Vector3r::Zero(),Attr::readonly,"tangential force of the contact law on body 2 [N], global frame"))
		((bool,plastic,false,Attr::readonly,"whether this is an :yref:`AnisoPlasticBondPhys` (a bond whose materials slip, break or re-form)"))
		((Real,misorientation,0,Attr::readonly,"cubic misorientation of the two bodies' orientations at formation [deg] (0 .. 62.8; 0 inside a grain); bonds above 1e-6 rad are grain-boundary bonds"))
		,
		createIndex();
	);
	// clang-format on
	REGISTER_CLASS_INDEX(AnisoBondPhys, NormShearPhys);
};
REGISTER_SERIALIZABLE(AnisoBondPhys);

// A bond of materials that slip, break or re-form: the state those modes need. Elastic
// bonds are plain AnisoBondPhys and carry none of it (the interaction loop reads every
// bond's object each step, so its size is part of the elastic law's cost).
class AnisoPlasticBondPhys : public AnisoBondPhys {
public:
	virtual ~AnisoPlasticBondPhys() = default;
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR(AnisoPlasticBondPhys,AnisoBondPhys,"An :yref:`AnisoBondPhys` with the state of crystallographic slip (:yref:`AnisoBondSlip`), failure (tension, plastic bending and twisting) and re-forming; created by the Ip2 functor for pairs whose materials have tau0, a strength or reformDistance set.",
		((Vector3r,plasticDisp,Vector3r::Zero(),Attr::readonly,"plastic relative displacement of the bond's ends from crystallographic slip, reference frame [m]; the force is -R K (R^T d - plasticDisp)"))
		((Real,slipGamma,0,Attr::readonly,"accumulated slip Gamma = sum of |delta gamma| over steps and systems (dimensionless)"))
		((Real,tauC,0,Attr::readonly,"current critical resolved shear stress [Pa]; 0: the bond does not slip"))
		((bool,slipping,false,Attr::readonly,"whether the bond slipped in the last step"))
		((Vector3r,hardeningParams,Vector3r::Zero(),Attr::readonly,"tau0, h0, tauSat [Pa] of the bond (mean of its two materials at formation)"))
		((int,hardeningLaw,0,Attr::readonly,"0 perfect, 1 linear, 2 voce"))
		((Vector3r,crystalConstants,Vector3r::Zero(),Attr::readonly,"C11, C12, C44 [Pa] used as local moduli by the slip return mapping"))
		((int,failureMode,0,Attr::readonly,"0 intact, 1 tension (crack), 2 bending (tilt), 3 twisting (twist); -1 for one step: released by :yref:`AnisoBondSlip` because the pair left the bonding distance (not a crack)"))
		((Vector3r,plasticRot,Vector3r::Zero(),Attr::readonly,"plastic relative rotation psi_p of the bond, reference frame [rad]; the moments act on psi - psi_p"))
		((Real,plasticRotAcc,0,Attr::readonly,"accumulated plastic rotation [rad]"))
		((Vector3r,strengths,Vector3r::Zero(),Attr::readonly,"tensile, bending and twisting strengths of the bond [Pa] (mean of its materials)"))
		((Real,rotationLimit,0,Attr::readonly,"accumulated plastic rotation at breakage [rad]"))
		((Real,reformDistance,0,Attr::readonly,"re-forming distance as a fraction of the bond radius (mean of the materials); 0 = never"))
		((long,reformCount,0,Attr::readonly,"how many times this bond was re-formed"))
		((Vector3r,plasticDisp0,Vector3r::Zero(),Attr::readonly,"plastic displacement carried over at the last (re-)formation [m]: the slip since then, plasticDisp - plasticDisp0, is what re-forming measures"))
		,
		createIndex(); plastic = true;
	);
	// clang-format on
	REGISTER_CLASS_INDEX(AnisoPlasticBondPhys, AnisoBondPhys);

public:
	// --- energy bookkeeping (O.trackEnergy; crystal_bond/energy.hpp) ---
	// Transient (not saved): after O.load the first step of each bond falls back to first order.
	crystal_bond::BondEnergyMemory energyMemory;                    // the law's last force and moment, reference frame
	Vector3r                       slipSinceLaw = Vector3r::Zero(); // d_p change made by AnisoBondSlip since the law's last step
	// --- end energy bookkeeping ---
	// --- slip engine hook (AnisoBondSlip, docs/performance.md "YADE slip: the slip table") ---
	// Transient. A bond that can slip (tauC > 0) has an entry in its AnisoBondSlip's slip table
	// (aniso_bond::SlipTable: its id and the index, set when the engine gathers its bonds; -1:
	// none yet), where
	// the law's own pass, with the force and both bodies' positions in cache, leaves the bond's
	// Love-Weber dipole D_b = -sym(f (x) l) for the engine's sum.
	long slipIndex = -1, slipTableId = -1;
	// crystal_bond::oneGrainBond of the bond's formation frames, set when AnisoBondSlip gathers
	// its bonds (-1: not known, e.g. just re-formed): the fused law then builds only the frame it
	// needs from the phys (in cache there), which measured cheaper than reading the engine's table
	signed char slipOneGrain = -1;
	// --- end slip engine hook ---
};
REGISTER_SERIALIZABLE(AnisoPlasticBondPhys);

// The formed bond of an interaction, or nullptr (not real, not ours, or not bonded yet).
inline const AnisoBondPhys* formedBond(const shared_ptr<Interaction>& I)
{
	if (!I->isReal()) return nullptr;
	const auto* phys = dynamic_cast<const AnisoBondPhys*>(I->phys.get());
	return (phys && phys->bonded) ? phys : nullptr;
}

// --- sorted formed bonds (one walk of the interaction container per bond generation) ---
// AnisoBondSlip, AnisoBondCreep and AnisoBondGuard's Lanczos pass each need the scene's formed
// bonds in a canonical order, (id1, id2): sums over bonds then do not depend on the
// container's history (erase moves the last interaction into the hole; O.load rebuilds it),
// so a saved and reloaded run continues bit for bit. The list is built once per bond
// generation (aniso_bond::bondGeneration: bonds formed, broken, re-formed) and per interaction
// container (held weakly: a new scene, O.reset or O.load gets a new container, and an expired
// one never compares equal), and shared by all of them. Serial engines only (not thread-safe).
namespace aniso_bond {
	long bondGeneration(); // BondRegistry.hpp
	// lean bond path: the formed bonds an AnisoBondArray holds outside the container (BondArray.cpp)
	const std::vector<shared_ptr<Interaction>>* arrayBonds(const Scene* scene);
}
struct FormedBondRef {
	shared_ptr<Interaction> I;    // keeps the interaction alive while cached
	AnisoBondPhys*          phys; // its formed bond (formedBond(I))
};
inline const std::vector<FormedBondRef>& sortedFormedBonds(const Scene* scene)
{
	struct Cache {
		boost::weak_ptr<InteractionContainer> container;
		long                                generation = -1;
		std::vector<FormedBondRef>          bonds;
	};
	static Cache c;
	const long gen = aniso_bond::bondGeneration();
	if (c.generation == gen && c.container.lock() == scene->interactions) return c.bonds;
	c.bonds.clear();
	for (const auto& I : *scene->interactions)
		if (const AnisoBondPhys* phys = formedBond(I)) c.bonds.push_back({ I, const_cast<AnisoBondPhys*>(phys) });
	// lean bond path (AnisoBondArray, BondArray.hpp): the bonds it holds outside the container
	if (const auto* held = aniso_bond::arrayBonds(scene))
		for (const auto& I : *held)
			if (const AnisoBondPhys* phys = formedBond(I)) c.bonds.push_back({ I, const_cast<AnisoBondPhys*>(phys) });
	std::sort(c.bonds.begin(), c.bonds.end(), [](const FormedBondRef& x, const FormedBondRef& y) {
		return std::make_pair(x.I->getId1(), x.I->getId2()) < std::make_pair(y.I->getId1(), y.I->getId2());
	});
	c.container  = scene->interactions;
	c.generation = gen;
	return c.bonds;
}
// --- end sorted formed bonds ---

// The Love-Weber stress of the particles, sigma_i = (1/V_i) sum over i's bonds of 1/2 D_b
// (crystal_bond/bond_slip.hpp), which AnisoBondSlip and AnisoBondCreep resolve on the slip
// systems. 1/V_i of every body, V_i = volumeFactor 4/3 pi r_i^3 (0 for non-spheres):
std::vector<Real> inverseParticleVolumes(const Scene* scene, Real volumeFactor); // Engines.cpp
// the branch x_b - x_a of a bond now, body b shifted by the periodic cell
inline Vector3r bondBranch(const Scene* scene, const Interaction& I)
{
	Vector3r l = Body::byId(I.getId2(), const_cast<Scene*>(scene))->state->pos - Body::byId(I.getId1(), const_cast<Scene*>(scene))->state->pos;
	if (scene->isPeriodic) l += scene->cell->intrShiftPos(I.cellDist);
	return l;
}
// adds the bond's dipole D_b = -sym(f (x) l) to its two particles' stresses
inline void addBondDipole(std::vector<Matrix3r>& sig, const std::vector<Real>& invV, const Interaction& I, const AnisoBondPhys& phys, const Vector3r& l)
{
	const Matrix3r D = crystal_bond::bondDipole(phys.normalForce + phys.shearForce, l);
	sig[I.getId1()] += 0.5 * invV[I.getId1()] * D;
	sig[I.getId2()] += 0.5 * invV[I.getId2()] * D;
}

// The core's response of one formed bond from the current state of its two bodies (body 2
// shifted by the periodic cell when the bond crosses it). Phys is AnisoBondPhys (elastic: no
// plastic members, the core's zero path) or AnisoPlasticBondPhys (the core subtracts its
// plasticDisp and plasticRot). Used by the law and by re-forming. branch (optional): also the
// branch x_2 - x_1 as bondBranch computes it ((pos2 - pos1) + shift: the same additions, so the
// same numbers), with the periodic shift computed once for both (the law's slip dipole).
template <class Phys>
void bondResponse(Scene* scene, const Interaction& I, const Phys& phys, crystal_bond::BondResponse& r, Vector3r* branch = nullptr)
{
	const State* s1 = Body::byId(I.getId1(), scene)->state.get();
	const State* s2 = Body::byId(I.getId2(), scene)->state.get();
	Vector3r     x2 = s2->pos;
	if (branch) *branch = s2->pos - s1->pos;
	if (scene->isPeriodic) {
		const Vector3r shift = scene->cell->intrShiftPos(I.cellDist);
		x2 += shift;
		if (branch) *branch += shift;
	}
	crystal_bond::evaluate(phys, s1->pos, x2, s1->ori * phys.invOriA0, s2->ori * phys.invOriB0, r);
}

class Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys : public IPhysFunctor {
	void formBond(const shared_ptr<Material>& m1, const shared_ptr<Material>& m2, const shared_ptr<Interaction>& I, AnisoBondPhys* phys);

public:
	// --- new neighbours (issue 8 item 3): AnisoBondSlip bonds a pair through the formation rule ---
	// Bond the pair of I now (I has its geometry; its phys is created when missing), unless it
	// is bonded or a broken bond (never across a crack). Serial callers only. Returns the bond
	// or nullptr (an error is queued for the guard, as in the loop).
	AnisoBondPhys* bondPair(const shared_ptr<Interaction>& I);
	// --- end new neighbours ---
	void go(const shared_ptr<Material>& m1, const shared_ptr<Material>& m2, const shared_ptr<Interaction>& I) override;
	void postLoad(Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys&); // validates radiusFactor
	// bondNow is a request for the step that runs next: setting it records that step's
	// iteration number (serial, from Python); the parallel loop only reads it. So no thread
	// ever writes shared state, and a new request on the following step is never lost.
	bool pyGetBondNow() const;
	void pySetBondNow(bool);
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys,IPhysFunctor,"Creates :yref:`AnisoBondPhys` for :yref:`CubicCrystalMat` pairs and forms bonds between spheres within the interaction distance (set the detection factors of the bounding and geometry functors). Bond length L_b is the centre distance, the bond radius R_c = radiusFactor * 2 R1 R2/(R1+R2), area A_b = pi R_c^2, stiffness K = (A_b/L_b) T(m) with T the material's modulus tensor along the bond. When the two bodies have different orientations (a grain boundary) each grain owns the part of the bond up to the contact point, R1/(R1+R2) and R2/(R1+R2) of its length, and the two parts act in series: K = (A_b/L_b) [f1 T1^-1 + f2 T2^-1]^-1 with f1 = R1/(R1+R2), f2 = R2/(R1+R2). Errors (non-positive-definite stiffness, NaN orientation) are raised by :yref:`AnisoBondGuard`, since they happen inside the parallel interaction loop; an invalid radiusFactor raises ValueError when set.",
		((long,bondNowIter,-1,Attr::hidden,"iteration at which bonds are to be formed on all current interactions (set through bondNow; -1 = none)"))
		((bool,bondOnNewContacts,false,,"form a bond on every new interaction"))
		((Real,radiusFactor,1.0,Attr::triggerPostLoad,"bond radius relative to the harmonic mean of the two radii (finite, > 0)"))
		,
		,
		.add_property("bondNow",&Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys::pyGetBondNow,&Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys::pySetBondNow,"set True to form bonds on all current interactions during the next step (reads True until that step has run, then False)")
	);
	// clang-format on
	FUNCTOR2D(CubicCrystalMat, CubicCrystalMat);
};
REGISTER_SERIALIZABLE(Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys);

class Law2_ScGeom6D_AnisoBondPhys_AnisoBond : public LawFunctor {
public:
	bool go(shared_ptr<IGeom>& ig, shared_ptr<IPhys>& ip, Interaction* I) override;
	Real elasticEnergy();
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(Law2_ScGeom6D_AnisoBondPhys_AnisoBond,LawFunctor,"Law of :yref:`AnisoBondPhys` bonds: force = -R K (R^T d - d_p) on body 2 (normal and shear together, so the off-diagonal coupling of the imposed tensor is kept; d_p the plastic displacement from slip, :yref:`AnisoBondSlip`), bending and twisting moments from the elastic part of the relative rotation of the bodies, torques about the midpoint of the bond's material points. Exactly objective under rigid rotations; forces are the gradient of the stored energy. When the material has strengths: breakage in tension, plastic bending and twisting capped at their yield moments, breakage at a rotation limit (crystal_bond/failure.hpp). Unbonded and broken pairs interact by contact while they overlap (compression only, Coulomb friction; crystal_bond/contact.hpp) and are dropped once apart.",
		,
		,
		.def("elasticEnergy",&Law2_ScGeom6D_AnisoBondPhys_AnisoBond::elasticEnergy,"Elastic energy stored in all bonds [J] (computed on demand, not during steps).")
	);
	// clang-format on
	FUNCTOR2D(ScGeom6D, AnisoBondPhys);

	// --- energy bookkeeping: O.energy indices (O.trackEnergy) ---
	int bondElasticIx = -1, contactElasticIx = -1, slipIx = -1, bendingIx = -1, twistingIx = -1, breakageIx = -1, frictionIx = -1;
	// --- end energy bookkeeping ---
	int reformIx = -1; // "reformDissip": bonds released when the particles' neighbourhood changed (new neighbours, issue 8)
	// AnisoBondSlip.fused: the slip steps that engine deferred, run by this law's next pass on
	// each bond before its force (set by the engine; null: nothing deferred, nothing to check)
	shared_ptr<aniso_bond::PendingSlip> pendingSlip;
	// AnisoBondSlip's per-bond table (dipoles, slip constants; set by the engine; null: none)
	shared_ptr<aniso_bond::SlipTable> slipTable;
};
REGISTER_SERIALIZABLE(Law2_ScGeom6D_AnisoBondPhys_AnisoBond);

class AnisoBondVolumetric : public GlobalEngine {
	struct Neighbour {
		Body::id_t id;
		Vector3i   cellDist; // shift of the neighbour relative to this body
		bool       operator==(const Neighbour& o) const { return id == o.id && cellDist == o.cellDist; }
	};
	struct Site {
		Body::id_t                              id;
		Real                                    coeff; // lambdaV * V_i
		std::vector<Neighbour>                  nb;    // sorted by (id, cellDist)
		std::vector<crystal_bond::Vec3>         l0;    // the site's own references (kept across re-formings, issue 8)
		std::vector<crystal_bond::Vec3>         g;     // A^-1 l0_j
	};
	std::vector<Site> sites;
	long              builtGeneration = -1;
	// the sites for the current bonds: from the formation arms the first time, then by the rule
	// of crystal_bond::updateVolumetricReference (docs/theory.md, "Re-forming with the volumetric
	// term"); commit: replace the engine's sites and book the energy of the changes
	void              build(bool commit = true);
	std::vector<Site> scratchSites;                // the guard's view of the sites between two steps (not committed)
	const std::vector<Site>& currentSites();
	// positions and cell at the last evaluation (trackEnergy only): the vectors' change for the swap energy
	std::vector<Vector3r> prevPos;
	Matrix3r              prevHSize = Matrix3r::Identity();
	long                  prevIter  = -1;

public:
	void action() override;
	void postLoad(AnisoBondVolumetric&); // validates lambdaV and volumeFactor, rebuilds the sites; after O.load, restores their references
	void preSave(AnisoBondVolumetric&);  // the sites' references into the saved arrays
	void postSave(AnisoBondVolumetric&);
	void resetReferences() { sites.clear(); referencesBuilt = false; builtGeneration = -1; }
	// adds this term's stiffness to the guard's per-body Gershgorin rows (2 per body)
	void addFrequencyBound(std::vector<double>& rows, const std::vector<double>& ism);
	// appends this term's sites at the current positions, for the guard's Lanczos estimate
	void addFrequencySites(std::vector<crystal_bond::FrequencySite>& sites);
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(AnisoBondVolumetric,GlobalEngine,"Many-body volumetric term: each bonded particle i stores E_i = 1/2 lambdaV V_i (ln J_i)^2, J_i the determinant of the least-squares deformation gradient of its bond vectors (engine-neutral core: crystal_bond/volumetric.hpp). Under affine strain it adds lambdaV (sum V_i / V) to C11 and C12 and nothing to C44, which is how the model reaches nickel's positive Cauchy pressure C12 - C44 that pairwise bonds cannot give. Objective, momentum-conserving, periodic-cell aware. Put it in the engine list after the InteractionLoop and before :yref:`AnisoBondGuard` (the guard refuses the other order, since its NaN check must see these forces), only in scenes that need it. Each site keeps its own reference vectors, keyed by neighbour id and periodic shift, taken from the bonds' formation arms when the term first sees the bonds: a re-formed bond keeps its pair, so its sites are unchanged (the term is the one never re-based); a change of a particle's neighbour set (a bond broken, released or formed between new neighbours) re-bases its site so that its deformation gradient and energy are continuous, and books the energy the change moves as reformDissip (docs/theory.md, 'Re-forming with the volumetric term'). The references are written by O.save.",
		((Real,lambdaV,0,Attr::triggerPostLoad,"volumetric modulus lambda_v [Pa] (finite, >= 0: a negative value would destabilise the crystal and make the time-step bound unsafe; ValueError)"))
		((Real,volumeFactor,1.0,Attr::triggerPostLoad,"V_i = volumeFactor * 4/3 pi r_i^3 (use 1/solid fraction so that sum V_i = cell volume; finite, > 0)"))
		((long,siteCount,0,Attr::readonly,"particles carrying the term (those with >= 3 non-coplanar bonds)"))
		((Matrix3r,stress,Matrix3r::Zero(),Attr::readonly,"contribution of the term to the Cauchy stress (tension positive) in a periodic cell [Pa], updated every step"))
		((Real,energy,0,Attr::readonly,"energy stored in the term [J], updated every step"))
		((long,siteChangeCount,0,Attr::readonly,"sites whose neighbour set changed (re-based, started or ended) since the engine was created; re-formings keep the sites and do not count"))
		((Real,swapEnergy,0,Attr::readonly,"energy booked as reformDissip by the sites' changes since the engine was created [J] (O.trackEnergy only)"))
		((bool,referencesBuilt,false,Attr::hidden,"the sites' references exist (taken from the formation arms at the first build); saved"))
		((std::vector<int>,savedSites,std::vector<int>(),Attr::hidden,"O.save only: (body id, neighbour count) of each site"))
		((std::vector<int>,savedNeighbours,std::vector<int>(),Attr::hidden,"O.save only: (id, cellDist) of each site's neighbours"))
		((std::vector<Vector3r>,savedL0,std::vector<Vector3r>(),Attr::hidden,"O.save only: each site's reference vectors"))
		,
		,
		.def("resetReferences",&AnisoBondVolumetric::resetReferences,"Forget the sites' references: the next step takes them from the bonds' formation arms again (for a scene whose bonds were all formed anew).")
	);
	// clang-format on
	DECLARE_LOGGER;
	int energyIx = -1; // O.energy index of "volumetricElastic" (O.trackEnergy)
	int reformIx = -1; // O.energy index of "reformDissip" (a site's change of neighbours)
};
REGISTER_SERIALIZABLE(AnisoBondVolumetric);

class AnisoBondSlip : public GlobalEngine {
	// The formed bonds, gathered once per bond generation (bonds formed, broken or
	// re-formed) instead of walking the whole interaction container every step: that walk,
	// two pointer hops per interaction, was most of this engine's cost in elastic steps.
	struct BondRef {
		shared_ptr<Interaction> I;       // keeps the interaction alive while cached
		AnisoBondPhys*          phys;
		AnisoPlasticBondPhys*   slipping; // non-null for bonds that can slip (tauC > 0)
	};
	std::vector<BondRef> bonds;
	long                 builtGeneration = -1;
	void                 gatherBonds();
	// --- per-bond arrays in the list's order (docs/performance.md, "YADE slip: the law's dipole and
	// per-bond arrays"): the slip loops were memory-bound on the interactions, the phys objects
	// and both bodies' states; these keep what they read in contiguous arrays, built with the list ---
	struct BondLine {           // bonds[k]: what the Love-Weber sum reads
		Body::id_t            id1, id2;
		long                  rec; // can slip (tauC > 0): its index in records (and the slip table), else -1
		const AnisoBondPhys*  phys;
		const Interaction*    I;
	};
	struct SlipRecord {         // a bond that can slip: what the screen reads, first (the slip
		Body::id_t            id1, id2; // constants that change only when the bond forms or re-forms,
		Real                  tauC;     // which bumps the generation, are in table->c)
		bool                  slipping; // = pp->slipping (likewise; fused: see mirrorsStale)
		AnisoPlasticBondPhys* pp;       // tauC = pp->tauC (written only by the slip step and at formation)
		Interaction*          I;
	};
	shared_ptr<aniso_bond::SlipTable> table; // per record: the law's dipoles, the slip constants (shared with the law)
	// 1/V_i of every body (inverseParticleVolumes' numbers), recomputed for a body only when its
	// radius (or volumeFactor) changed: the pow per body and step was 1 % of a check step
	std::vector<Real> invV, invVRadius;
	Real              invVFactor = -1;
	void              updateInverseVolumes();
	// --- fused slip step (fused = true; FusedSlip.hpp) ---
	shared_ptr<aniso_bond::PendingSlip> pending;          // what the law's next pass needs to run this step's slip steps
	bool                                mirrorsStale = false; // the law changed tauC / slipping behind the records' mirrors
	std::vector<long>                   unstepped;        // records the law did not step in this iteration (slipped here)
	std::vector<char>                   stamped;          // per line: its dipole came from the law (parallel sum)
	bool                                anyReforms = false; // some record has a re-forming distance
	Law2_ScGeom6D_AnisoBondPhys_AnisoBond* fusedLaw() const; // the scene's law, or nullptr
	bool                                deferThisStep() const;
	void                                collectPending();  // the law's counts and error of the pending steps it ran
	// --- end fused slip step ---
	std::vector<BondLine>    lines;
	std::vector<SlipRecord>  records;
	std::vector<Matrix3r>    sig, dip;        // per particle, per bond (scratch, kept between steps)
	std::vector<long>        slipList, start, inc;
	std::vector<char>        reformedAt;
	std::vector<Quaternionr> oris;            // the bodies' orientations of this step
	// --- end per-bond arrays ---
	// new neighbours (issue 8 item 3): release and bond the pairs of particles that re-formed a bond
	void                 updateNeighbourhoods(std::vector<Body::id_t>& ids);

public:
	void action() override;
	void postLoad(AnisoBondSlip&); // validates neighbourDistance
	void preSave(AnisoBondSlip&);  // O.save: flush() first (engines are written before the interactions)
	void flush();                  // run the slip steps deferred to the next force pass now
	virtual ~AnisoBondSlip();
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(AnisoBondSlip,GlobalEngine,"Crystallographic slip of :yref:`AnisoBondPhys` bonds whose material has tau0 > 0 (engine-neutral core: crystal_bond/bond_slip.hpp, slip.hpp). Each step: the Love-Weber stress of every particle from its bonds' forces (sigma_i = (1/V_i) sum 1/2 D_b, D_b = -sym(f_b (x) l_b)), the mean of the two particles' stresses as the bond's local stress, the return mapping onto the Schmid polyhedron of the bond's grain(s) (rate-independent, implicit hardening), and the plastic displacement eps_p l0 it implies; the law uses it from the next step on. Put it after the InteractionLoop and before :yref:`AnisoBondGuard`.",
		((Real,volumeFactor,1.0,,"V_i = volumeFactor * 4/3 pi r_i^3 in the particles' Love-Weber stress (1/solid fraction in a packing, so that sum V_i is the volume)"))
		((long,slippingCount,0,Attr::readonly,"bonds that slipped in the last step"))
		((long,reformedCount,0,Attr::readonly,"bonds re-formed since the engine was created"))
		((Real,neighbourDistance,0,Attr::triggerPostLoad,"new neighbours (bonds between particles that become neighbours under large strain): when a particle re-forms one of its bonds, its bonds whose centres are now farther apart than neighbourDistance (r1+r2) are released and its unbonded pairs within it (not broken bonds) are bonded, stress-free in shear, carrying the contact's normal force, with the mean slip of the particles' bonds (docs/theory.md, 'New neighbours'). < 0: the interactionDetectionFactor of the scene's Ig2 (the distance the first bonds were formed within); 0 (default): off (re-forming keeps each pair; the plastic calibrations in calibration/params were made so); > 0: this factor. Costs nothing in a step without re-forming"))
		((long,newBondCount,0,Attr::readonly,"bonds formed between new neighbours since the engine was created"))
		((long,releasedCount,0,Attr::readonly,"bonds released because their pair left the bonding distance, since the engine was created"))
		((bool,fused,true,,"fused slip step (the default since 2026-12-15; forces bit for bit those of the default order, 13-27 % less CPU serially, docs/performance.md): the slip step of step n (return mapping, hardening, re-forming) runs in the law's force pass of step n+1, on each bond just before its force, with the particles' stresses and orientations of step n kept by this engine, instead of in a second pass over the bonds. So between steps the bonds' plasticDisp, slipGamma, tauC, slipping and reformCount (and slippingCount, reformedCount, O.energy's reformDissip) may be those of step n-1: a step is deferred only inside O.run(n) (not its last step, not O.step(), not an unbounded O.run()), never before a periodic engine (PyRunner ...) placed after this engine or before the InteractionLoop runs (one between the two sees the same state in either order), and O.save flushes; otherwise call :yref:`flush<AnisoBondSlip.flush>`. Scenes with creep (AnisoBondCreep) or new neighbours (neighbourDistance != 0) run the default order (docs/theory.md, 'In the engines: the order of a step'). Default True; False when CRYSTAL_DEM_SLIP_FUSED=0 is set in the environment (to run a test suite in the default order; =1 forces True, as the default)"))
		((long,deferredCount,0,Attr::readonly,"steps whose slip steps were deferred to the next force pass (fused) since the engine was created"))
		,
		fused = aniso_bond::fusedSlipDefault();
		,
		.def("flush",&AnisoBondSlip::flush,"Fused mode: run now the slip steps deferred to the next force pass, so that the bonds' slip state is that of the last step (a no-op when nothing is deferred). Called by O.save.")
	);
	// clang-format on
	DECLARE_LOGGER;
	int reformIx = -1; // O.energy index of "reformDissip" (O.trackEnergy)
};
REGISTER_SERIALIZABLE(AnisoBondSlip);

class AnisoBondGuard : public GlobalEngine {
	// What the critical time step was computed from: the bond set (generation), each
	// volumetric engine's parameters, and every body's mass, inertia and fixedness. Compared
	// every step (O(bodies), negligible against the bond loop), so the bound is never stale.
	long                checkedGeneration = -1;
	std::vector<double> checkedInputs, scratchInputs;
	Real                warnedDt = -1; // 'warn' policy: warn once per (dt, bound) pair
	std::string         validPolicy = "error", validEstimate = "lanczos";
	Real                validSafety = 0.96;
	void                boundInputs(std::vector<double>& in) const;
	void                checkEngineOrder() const;
	void                lanczosEstimate(const std::vector<double>& ism, const std::vector<double>& isI); // sets lanczos*
	Real                integratorDamping() const; // the NewtonIntegrators' largest damping

public:
	void action() override;
	void postLoad(AnisoBondGuard&); // validates timeStepPolicy, estimate, safetyFactor
	Real computeCriticalDt();
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(AnisoBondGuard,GlobalEngine,"Serial checks for anisotropic bond scenes; put it after the :yref:`InteractionLoop` and after :yref:`AnisoBondVolumetric` (it refuses to run before it). (1) Raises, as a Python exception, any error met while forming bonds inside the parallel interaction loop (non-positive-definite stiffness, NaN orientation). (2) Computes the critical time step of the bonded system whenever anything it depends on changes (bonds, masses, inertias, fixed bodies, the volumetric engines and their parameters), and refuses every step with O.dt above it (policy 'error'), or warns ('warn'). Two estimates (:yref:`estimate<AnisoBondGuard.estimate>`): 'lanczos' (default), the largest eigenfrequency itself by Lanczos on the mass-normalised stiffness (crystal_bond/timestep.hpp, volumetric term included), reported with a safety factor: criticalDt = max(gershgorinDt, safetyFactor * lanczosDt); 'gershgorin', a rigorous Gershgorin upper bound of the largest eigenfrequency (translations and rotations, volumetric term included), measured 2.5-3.0x below the stability limit. Both are divided by sqrt(1 + damping) of the NewtonIntegrator (its local damping scales accelerations by up to 1 + damping). A moving bonded body with zero or negative mass or inertia is an error. (3) Every nanCheckPeriod steps, raises if a force or torque is not finite.",
		((Real,criticalDt,-1,Attr::readonly,"critical time step of the bonded system [s] from the chosen estimate: 2/omega_max with omega_max from the Gershgorin bound ('gershgorin'), or max(gershgorinDt, safetyFactor * lanczosDt) ('lanczos'); -1 before the first check"))
		((Real,gershgorinDt,-1,Attr::readonly,"2/(omega_bound sqrt(1 + damping)) from the Gershgorin bound [s] (rigorous: below the stability limit), computed with either estimate; -1 before the first check"))
		((Real,lanczosDt,-1,Attr::readonly,"2/sqrt(theta (1 + damping)) [s], theta the Lanczos estimate of omega_max^2 (a Rayleigh quotient, so the stable step is below this value): the estimated stability limit; -1 unless estimate='lanczos' ('gershgorin' pays nothing for it)"))
		((long,lanczosIterations,0,Attr::readonly,"Hessian-vector products of the last Lanczos estimate (each costs about one pass of 12x12 products over the bonds)"))
		((Real,lanczosResidual,0,Attr::readonly,"relative residual |H s - theta s|/theta of the top Ritz pair of the last Lanczos estimate (an eigenvalue lies within it)"))
		((long,bondCount,0,Attr::readonly,"number of bonds at the last check"))
		((Real,damping,0,Attr::readonly,"the largest NewtonIntegrator.damping at the last check: YADE's local damping scales accelerations by up to 1 + damping, so gershgorinDt and lanczosDt (hence criticalDt) are divided by sqrt(1 + damping) (docs/theory.md, 'Critical time step'); a change of the damping triggers a recomputation"))
		((string,timeStepPolicy,"error",Attr::triggerPostLoad,"what to do when O.dt > criticalDt: 'error' (raise, every step), 'warn' (log once per change), 'off'; anything else is a ValueError"))
		((string,estimate,"lanczos",Attr::triggerPostLoad,"'lanczos' (default: the largest eigenfrequency by Lanczos, safe with probability 1 - 1e-6 over start vectors for the linearised system, 2.5-2.9x the bound's step; docs/theory.md, 'Critical time step') or 'gershgorin' (the rigorous bound; cheaper to recompute, for scenes whose bonds break every few steps); anything else is a ValueError"))
		((Real,safetyFactor,0.96,Attr::triggerPostLoad,"'lanczos': criticalDt = safetyFactor * lanczosDt (at least gershgorinDt); in (0, 1), ValueError otherwise. It sets the Lanczos iterations: theta >= safetyFactor^2 omega_max^2 with probability 1 - 1e-6"))
		((int,nanCheckPeriod,100,,"check forces and torques for NaN/inf every this many steps (0 = never)"))
		,
		,
		.def("computeCriticalDt",&AnisoBondGuard::computeCriticalDt,"Recompute :yref:`criticalDt<AnisoBondGuard.criticalDt>` now and return it.")
	);
	// clang-format on
	DECLARE_LOGGER;
};
REGISTER_SERIALIZABLE(AnisoBondGuard);

} // namespace yade
