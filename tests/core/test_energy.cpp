// Unit tests of the energy bookkeeping (crystal_bond/energy.hpp, issue 8 item 6): the
// second-order dissipation formulas against closed forms (linear-hardening slip, plastic
// bending, breakage, Coulomb friction), and the energy identity of the scheme the engines
// run (the law's force with the previous step's slip): work in = stored + dissipated.
#include <crystal_bond/bond_slip.hpp>
#include <crystal_bond/contact.hpp>
#include <crystal_bond/energy.hpp>
#include <crystal_bond/failure.hpp>

#include <gtest/gtest.h>

using namespace crystal_bond;

namespace {
struct EBond : BondState {
	Vec3 plasticDisp = Vec3::Zero();
	Vec3 plasticRot  = Vec3::Zero();
};

const CubicConstants kNi{ 221e9, 145e9, 102e9 };
constexpr double     kR = 1e-3, kL = 2e-3;

// a bond along the crystal's [100] (crystal = global frame): K = (A/L) diag(C11, C44, C44)
EBond bondAlongX()
{
	BondMaterial mat;
	mat.C = kNi;
	EBond b;
	static_cast<BondState&>(b) = formBond(mat, mat, Vec3::Zero(), Vec3(kL, 0, 0), kR, kR, Quat::Identity(), Quat::Identity());
	return b;
}

Quat rotY(double a) { return Quat(Eigen::AngleAxisd(a, Vec3::UnitY())); }
} // namespace

// A bond along [100] sheared along [010], its slip driven by its own stress sigma = D / V with
// V = A L / 4: then the bond answers a plastic shear strain exactly as the crystal's C44 does,
// so one return mapping puts its force on the yield surface; slip on the {111}<110> systems of
// Schmid factor 1/sqrt(6) is pure xy shear and d_p stays along y. On the plateau the force is
// f = 2 V tau_c / (m L) and d_p = m Gamma L / 2, so the plastic work is the volume times
//     integral tau_c dGamma = V (tau0 Gamma + h0 Gamma^2 / 2)          (linear hardening),
// which the midpoint formula (mean of the forces before and after each slip) reproduces to
// round-off when a load step lands on the yield point.
TEST(Energy, SlipDissipationOfALinearlyHardeningBondIsTheClosedForm)
{
	EBond        b  = bondAlongX();
	const double ks = b.stiffness(1, 1), V = b.area * kL / 4, m = 1 / std::sqrt(6.0);
	ASSERT_NEAR(ks, b.area / kL * kNi.C44, 1e-9 * ks);
	Hardening h;
	h.law  = HardeningLaw::Linear;
	h.tau0 = 100e6;
	h.h0   = 5e9;
	const double fy = 2 * V * h.tau0 / (m * kL), gy = fy / ks;
	const Vec3   l0(kL, 0, 0);
	SlipBondState st;
	Vec3          applied = Vec3::Zero(); // reference-frame force of the last step
	double        D = 0, W = 0;
	int           firstSlip = -1;
	for (int k = 1; k <= 200; ++k) {
		const double g = k * gy / 20; // step 20 lands on the yield point
		BondResponse r;
		evaluate(b, Vec3::Zero(), Vec3(kL, g, 0), Quat::Identity(), Quat::Identity(), r);
		const Vec3 before = st.plasticDisp;
		// only the shear part of the bond's stress drives it: this one-bond "crystal" is 4x
		// stiffer than C11 along its axis (V matches the shear), so the return mapping's
		// correction would overshoot there and amplify round-off of a degenerate 8-system
		// slip choice (1e-16 of xx plastic strain grows 6.7x a step; a real crystal's bonds
		// are softer than C, slip.hpp). Pure xy shear is the loading this test is about.
		Mat3 sig = Mat3::Zero();
		sig(0, 1) = sig(1, 0) = (bondDipole(r.force, l0) / V)(0, 1);
		const auto proj = bondSlipStep(st, sig, Mat3::Identity(), Mat3::Identity(), kNi, h, l0);
		if (!proj.elastic && firstSlip < 0) firstSlip = k;
		b.plasticDisp = st.plasticDisp;
		evaluate(b, Vec3::Zero(), Vec3(kL, g, 0), Quat::Identity(), Quat::Identity(), r); // the returned force
		const Vec3 f = referenceForce(r);
		D += plasticWork(st.plasticDisp - before, applied, f);
		W += 0.5 * (applied + f).dot(Vec3(0, gy / 20, 0));
		applied = f;
		if (k > 20) { // on the yield surface: m sigma_xy = tau_c(Gamma)
			EXPECT_NEAR(m * f.y() * kL / (2 * V), h.tauC(st.Gamma), 1e-9 * h.tau0) << k;
		}
	}
	EXPECT_EQ(firstSlip, 21);
	// d_p along y only (pure xy plastic shear), d_p = m Gamma L / 2
	EXPECT_LT(std::abs(st.plasticDisp.x()) + std::abs(st.plasticDisp.z()), 1e-12 * st.plasticDisp.y());
	EXPECT_NEAR(st.plasticDisp.y(), m * st.Gamma * kL / 2, 1e-10 * st.plasticDisp.y());
	const double closed = V * (h.tau0 * st.Gamma + 0.5 * h.h0 * st.Gamma * st.Gamma);
	ASSERT_GT(st.Gamma, 1e-3); // yields through 9 times the yield displacement
	EXPECT_NEAR(D / closed, 1.0, 1e-14) << "D " << D << " closed " << closed;
	// and the work done on the bond is what it stores plus what slip dissipated
	BondResponse r;
	evaluate(b, Vec3::Zero(), Vec3(kL, 200 * gy / 20, 0), Quat::Identity(), Quat::Identity(), r);
	EXPECT_NEAR((r.energy + D) / W, 1.0, 1e-13);
}

// The scheme of the engines: the law applies the force with the plastic displacement of the
// previous step's slip, and bondEnergyStep charges that slip against the mean of the two law
// forces around it. Along any path (here: shear out and back, stretch and compression, with
// slip on a tilted crystal, several systems) the agent's work, the trapezoid of the applied
// forces, equals the stored energy plus the slip dissipation to round-off.
TEST(Energy, LaggedSlipOfTheEnginesClosesTheBalanceToRoundOff)
{
	EBond        b = bondAlongX();
	const double V = b.area * kL / 4;
	Hardening    h;
	h.law    = HardeningLaw::Voce;
	h.tau0   = 80e6;
	h.h0     = 3e9;
	h.tauSat = 150e6;
	const Mat3 Q = Quat(Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized())).toRotationMatrix();
	const Vec3 l0(kL, 0, 0);
	SlipBondState    st;
	BondEnergyMemory mem;
	Vec3             pending = Vec3::Zero(), xPrev(kL, 0, 0), fPrev = Vec3::Zero();
	double           W = 0, Dslip = 0, Dfirst = 0, E = 0;
	const int        N = 3000;
	for (int n = 0; n <= N; ++n) {
		const double t = double(n) / N;
		const Vec3   x(kL * (1 + 2e-3 * std::sin(3 * t)), 6e-3 * kR * std::sin(2 * M_PI * t), 2e-3 * kR * (1 - std::cos(M_PI * t)));
		BondResponse r;
		evaluate(b, Vec3::Zero(), x, Quat::Identity(), Quat::Identity(), r);
		const BondEnergyStep e = bondEnergyStep(b, r, pending, Vec3::Zero(), false, n, mem);
		Dslip += e.slip;
		Dfirst += pending.dot(referenceForce(r)); // first order: the force after the slip only
		E = e.elastic;
		const Vec3 f = referenceForce(r); // = -(force on b): what the agent applies
		W += 0.5 * (fPrev + f).dot(x - xPrev);
		fPrev = f, xPrev = x;
		const Vec3 before = st.plasticDisp;
		bondSlipStep(st, bondDipole(r.force, l0) / V, Q, Q, kNi, h, l0);
		pending       = st.plasticDisp - before;
		b.plasticDisp = st.plasticDisp; // used by the next step's law
	}
	ASSERT_GT(st.Gamma, 5e-3);
	ASSERT_GT(Dslip, 0.3 * W); // mostly plastic
	EXPECT_NEAR((E + Dslip) / W, 1.0, 1e-13) << "E " << E << " D " << Dslip << " W " << W;
	// measured 9e-16 (3000 steps). The first-order formula misses half a step's elastic work
	// per slipping step: measured -5.9e-4 of the work here; this is what the midpoint is for
	EXPECT_GT(std::abs((E + Dfirst) / W - 1), 1e-4);
}

// Plastic bending at the yield moment M_y, then breakage at the rotation limit. Both particles
// turn by -theta/2 and +theta/2 about y and b sits at L cos(theta/2): no relative displacement,
// a pure bending rotation psi = theta e_y, exact in theta. Closed forms: bending dissipation
// M_y (theta - theta_y), and at the break the bilinear energy 1/2 M_y (theta_y + dtheta).
TEST(Energy, PlasticBendingAndBreakageEnergiesAreTheClosedForms)
{
	EBond         b = bondAlongX();
	FailureParams p;
	p.bendingStrength = 300e6;
	const double Rb = std::sqrt(b.area / M_PI), My = p.bendingStrength * M_PI * Rb * Rb * Rb / 4, thy = My / b.kBend, dth = thy / 10;
	p.rotationLimit = 1.55 * thy; // passed in the step that takes the plastic rotation to 1.6 theta_y
	FailureState     st;
	BondEnergyMemory mem;
	double           Dbend = 0, Dtwist = 0, released = 0, W = 0, Mprev = 0, E = 0;
	int              broke = -1;
	for (int k = 0; k <= 100 && broke < 0; ++k) {
		const double th = k * dth;
		BondResponse r;
		evaluate(b, Vec3::Zero(), Vec3(kL * std::cos(th / 2), 0, 0), rotY(-th / 2), rotY(th / 2), r);
		ASSERT_LT(r.force.norm(), 1e-9 * My / kL);
		const Vec3     psiP0 = st.plasticRot;
		const BondMode mode  = failureStep(b, st, p, r);
		b.plasticRot         = st.plasticRot;
		const BondEnergyStep e = bondEnergyStep(b, r, Vec3::Zero(), st.plasticRot - psiP0, mode != BondMode::Intact, k, mem);
		Dbend += e.bending;
		Dtwist += e.twisting;
		released += e.breakage;
		if (mode != BondMode::Intact) {
			broke = k;
			break;
		}
		const double M = referenceMoment(r).y();
		if (k > 0) W += 0.5 * (Mprev + M) * dth;
		Mprev = M;
		E     = e.elastic;
	}
	ASSERT_EQ(broke, 26); // plastic rotation 1.6 theta_y > 1.55 theta_y after 16 plastic steps
	const double thLast = 25 * dth;
	// measured 4e-16, 2e-16, 0
	EXPECT_NEAR(Dbend / (My * (thLast - thy)), 1.0, 1e-14);
	EXPECT_EQ(Dtwist, 0.0);
	EXPECT_NEAR(E / (0.5 * My * thy), 1.0, 1e-14);
	EXPECT_NEAR((E + Dbend) / W, 1.0, 1e-14);
	EXPECT_NEAR(released / (0.5 * My * (thy + dth)), 1.0, 1e-14);
}

// Coulomb sliding at a fixed overlap: the tangential spring reaches mu F_n after u_y = mu F_n / k_s
// (a step lands on it), then slides; friction dissipates mu F_n (u - u_y). Along a wandering
// path in the tangent plane the work done equals the spring energy plus the friction to
// round-off (the end-of-step formula does not: it misses the onset of each slide).
TEST(Energy, FrictionWorkOfASlideIsTheClosedFormAndClosesTheBalance)
{
	const ContactParams p{ 2e8, 1e8, 0.4 };
	const double        delta = 1e-6, cap = p.mu * p.kn * delta, uy = cap / p.ks, dt = 1e-8;
	const Vec3          xb(0, 0, 2 * kR - delta);
	{
		Vec3   shear = Vec3::Zero();
		double fr = 0, old = 0;
		for (int k = 1; k <= 50; ++k) {
			const ContactResponse c = contactStep(shear, p, Vec3::Zero(), xb, kR, kR, Vec3::Zero(), Vec3(uy / 10 / dt, 0, 0), Vec3::Zero(), Vec3::Zero(), dt);
			fr += c.friction;
			old += c.dissipated;
			EXPECT_NEAR(c.elastic, 0.5 * (cap / p.mu) * (cap / p.mu) / p.kn + 0.5 * shear.squaredNorm() / p.ks, 1e-12 * c.elastic);
		}
		// measured 4e-16 (-O1) and 1e-13 (-O3): the step that lands on the cap decides by
		// round-off whether the slide starts there
		EXPECT_NEAR(fr / (cap * (50 * uy / 10 - uy)), 1.0, 1e-12);
		EXPECT_NEAR(old / fr, 1.0, 1e-12); // steady sliding: the two formulas agree
	}
	Vec3   shear = Vec3::Zero(), sPrev = Vec3::Zero();
	double W = 0, D = 0, Dold = 0, E = 0;
	for (int k = 1; k <= 400; ++k) {
		const double a = 0.05 * k * k / 400.0;
		const Vec3   v = (0.23 * uy / dt) * Vec3(std::cos(a), std::sin(a), 0) * (k % 97 < 60 ? 1.0 : -0.7);
		const ContactResponse c = contactStep(shear, p, Vec3::Zero(), xb, kR, kR, Vec3::Zero(), v, Vec3::Zero(), Vec3::Zero(), dt);
		W -= 0.5 * (sPrev + shear).dot(v * dt); // the agent moves b against the spring
		sPrev = shear;
		D += c.friction;
		Dold += c.dissipated;
		E = 0.5 * shear.squaredNorm() / p.ks;
	}
	ASSERT_GT(D, 0.5 * W);
	// measured 4e-16; the end-of-step formula (dissipated) 1.1e-3
	EXPECT_NEAR((E + D) / W, 1.0, 1e-14);
	EXPECT_GT(std::abs((E + Dold) / W - 1), 1e-4);
}

// Re-forming in the lagged scheme: when a bond has slipped past a distance it is formed anew at
// the current positions, carrying its force (carryOver); the swap's energy change is booked at
// once, and the slip of that step, seen from the new bond (carryEnergyMemory), is charged by the
// next step against the mean of the forces like any slip; with the swap correction (the new
// bond's stiffness is not the old one's) the balance closes to round-off.
TEST(Energy, ReformingKeepsTheBalance)
{
	BondMaterial mat;
	mat.C = kNi;
	EBond        b = bondAlongX();
	const double V = b.area * kL / 4;
	Hardening    h;
	h.law  = HardeningLaw::Linear;
	h.tau0 = 80e6;
	h.h0   = 2e9;
	const Mat3       Q = Quat(Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized())).toRotationMatrix();
	SlipBondState    st;
	BondEnergyMemory mem;
	Vec3             pending = Vec3::Zero(), xPrev(kL, 0, 0), fPrev = Vec3::Zero(), dp0 = Vec3::Zero();
	double           W = 0, Dslip = 0, Dreform = 0, E = 0;
	int              reformed = 0;
	const int        N = 3000;
	for (int n = 0; n <= N; ++n) {
		const double t = double(n) / N;
		const Vec3   x(kL * (1 + 2e-3 * std::sin(3 * t)), 6e-3 * kR * std::sin(2 * M_PI * t), 2e-3 * kR * (1 - std::cos(M_PI * t)));
		BondResponse r;
		evaluate(b, Vec3::Zero(), x, Quat::Identity(), Quat::Identity(), r);
		const BondEnergyStep e = bondEnergyStep(b, r, pending, Vec3::Zero(), false, n, mem);
		Dslip += e.slip;
		E = e.elastic;
		const Vec3 f = referenceForce(r);
		W += 0.5 * (fPrev + f).dot(x - xPrev);
		fPrev = f, xPrev = x;
		const Vec3 before = st.plasticDisp;
		bondSlipStep(st, bondDipole(r.force, b.armA - b.armB) / V, Q, Q, kNi, h, b.armA - b.armB);
		pending       = st.plasticDisp - before;
		b.plasticDisp = st.plasticDisp;
		if ((st.plasticDisp - dp0).norm() > 1e-3 * std::sqrt(b.area / M_PI)) {
			BondResponse ra;
			evaluate(b, Vec3::Zero(), x, Quat::Identity(), Quat::Identity(), ra); // after this step's slip
			EBond nb;
			static_cast<BondState&>(nb) = formBond(mat, mat, Vec3::Zero(), x, kR, kR, Quat::Identity(), Quat::Identity());
			Vec3 dp, pr;
			carryOver(nb, ra.force, ra.moment, dp, pr);
			double correction = 0;
			pending = carryEnergyMemory(b, nb, ra.rotation, pending, mem, correction);
			Dreform += ra.energy - carriedEnergy(nb, ra.force, ra.moment, dp) - correction;
			nb.plasticDisp = dp;
			b              = nb;
			st.plasticDisp = dp0 = dp; // the slip step works on the new bond's plastic displacement
			++reformed;
		}
	}
	ASSERT_GT(reformed, 5);
	ASSERT_GT(Dslip, 0.3 * W);
	// measured 19 re-formings, swaps 8e-5 of the work, balance 3.8e-15 (without the swap
	// correction of carryEnergyMemory -1.2e-6)
	EXPECT_NEAR((E + Dslip + Dreform) / W, 1.0, 1e-13);
}

// A bond broken at its rotation limit while its faces overlap (issue 8: the free-cluster
// balance with breakage). Two spheres of radius R at L = 2R (touching at formation); b is
// pushed into a (overlap), then bent about y while sheared along y (plastic bending, then
// breakage at the rotation limit), and keeps sliding on a after the break; the contact of the
// broken pair (brokenBondContactParams) takes over in the step of the break, as both engines
// do. The agent's work is the engines' own: the trapezoid of the forces and torques applied,
// with the velocities that moved the positions (leapfrog), so the balance
// work = stored + bending + breakage + friction is exact up to the trapezoid of the bond's
// nonlinear kinematics. Booking the bond's mid-step energy as released in full (bondEnergyStep
// alone) counts the contact's share twice; contactTakeover subtracts it.
TEST(Energy, BreakWithOverlappingFacesHandsItsEnergyToTheContact)
{
	EBond         b = bondAlongX();
	FailureParams p;
	p.bendingStrength = 300e6;
	const double Rb = std::sqrt(b.area / M_PI), My = p.bendingStrength * M_PI * Rb * Rb * Rb / 4, thy = My / b.kBend;
	p.rotationLimit = 0.5 * thy;
	const ContactParams cp = brokenBondContactParams(b, 0.3);
	const double        dt = 1e-8, kn = cp.kn;
	const double        delta0 = 4 * My / (kL * kn); // overlap: normal force 4 M_y / L, comparable with the moment's energy
	const int           N1 = 40, N = 400;
	Vec3             xb(kL, 0, 0), shear = Vec3::Zero();
	Quat             Db = Quat::Identity();
	FailureState     st;
	BondEnergyMemory mem;
	Vec3             fPrev = Vec3::Zero(), tPrev = Vec3::Zero();
	double           W = 0, Dbend = 0, released = 0, naive = 0, Dfric = 0, E = 0;
	int              broke = -1;
	for (int n = 1; n <= N; ++n) {
		// velocities of this step (moved x_{n-1} -> x_n): push in, then bend and shear
		const Vec3 v = n <= N1 ? Vec3(-delta0 / (N1 * dt), 0, 0) : Vec3(0, 0.02 * thy * kR / dt, 0);
		const Vec3 w = n <= N1 ? Vec3::Zero() : Vec3(0, 0.05 * thy / dt, 0);
		xb += v * dt;
		if (w.norm() > 0) Db = (Quat(Eigen::AngleAxisd(w.norm() * dt, w.normalized())) * Db).normalized();
		Vec3 f, tB;
		if (broke < 0) {
			BondResponse r;
			evaluate(b, Vec3::Zero(), xb, Quat::Identity(), Db, r);
			const Vec3     psiP0 = st.plasticRot;
			const BondMode mode  = failureStep(b, st, p, r);
			b.plasticRot         = st.plasticRot;
			const BondEnergyStep e = bondEnergyStep(b, r, Vec3::Zero(), st.plasticRot - psiP0, mode != BondMode::Intact, n, mem);
			Dbend += e.bending;
			if (mode == BondMode::Intact) {
				f = r.force, tB = r.torqueB, E = e.elastic;
			} else {
				broke = n;
				released += e.breakage;
				naive += e.breakage;
			}
		}
		if (broke >= 0) { // the contact, from the step of the break on
			const ContactResponse c = contactStep(shear, cp, Vec3::Zero(), xb, kR, kR, Vec3::Zero(), v, Vec3::Zero(), w, dt);
			EXPECT_TRUE(c.touching) << n;
			if (n == broke) released -= contactTakeover(c, dt);
			Dfric += c.friction;
			f = c.force, tB = c.torqueB, E = c.elastic;
		}
		// work done on the pair by the agent that moves b (a is held): minus the trapezoid of
		// the pair's forces on b
		W -= 0.5 * ((fPrev + f).dot(v) + (tPrev + tB).dot(w)) * dt;
		fPrev = f, tPrev = tB;
	}
	ASSERT_GT(broke, N1 + 5);
	ASSERT_GT(Dbend, 0);
	ASSERT_GT(Dfric, 0.1 * W); // the pieces slide after the break
	const double balance = (E + Dbend + released + Dfric - W) / W, before = (E + Dbend + naive + Dfric - W) / W;
	// measured -8.8e-9 of the work (-1.4e-9, -2.4e-10, -5.5e-11 with 2, 4, 8 times smaller
	// increments: the trapezoid of the bond's nonlinear kinematics, second order); without the
	// take-over +3.6e-2 (the contact's share, 3.2e-4 J, whatever the increments)
	EXPECT_NEAR(balance, 0.0, 2e-8) << "W " << W << " E " << E << " released " << released << " friction " << Dfric;
	EXPECT_GT(before, 1e-2);
	EXPECT_NEAR((naive - released) / (0.5 * kn * delta0 * delta0), 1.0, 0.05); // what the contact keeps: about its normal spring's energy
}
