// The scalar bond evaluation of crystal_bond/bond.hpp (evaluateImpl on plain doubles, written
// for speed: no Eigen 3-vector packets in the force loop) against the Eigen expressions it
// replaced, kept here verbatim as the reference. Both must give the same numbers bit for bit,
// for elastic bonds, for bonds with plastic displacement and rotation (BondRecord), through a
// history view with a row-major stiffness map (LIGGGHTS' ForceView), at small and large
// rotations (both branches of rotationVector) and for near-antipodal rotation pairs (the sign
// choice of the mid-rotation). A rounding difference anywhere shows up as a non-zero difference.
#include <crystal_bond/bond.hpp>
#include <crystal_bond/state.hpp>

#include <gtest/gtest.h>
#include <cstring>
#include <random>

using namespace crystal_bond;

namespace {
// crystal_bond::evaluateImpl as of commit f34a026 (Eigen 3-vectors), verbatim
template <bool Full, class Bond>
void referenceEvaluate(const Bond& b, const Vec3& xa, const Vec3& xb, const Quat& Da, const Quat& Db, BondResponse& out)
{
	const Mat3 R  = midRotationMatrix(Da, Db);
	const Vec3 ua = rotationIncrement(Da, b.armA), ub = rotationIncrement(Db, b.armB);
	const Vec3 d  = ((xb - xa) - (b.armA - b.armB)) + (ub - ua);
	const Vec3 dr = R.transpose() * d - plasticDisplacement(b, 0);
	const Vec3 fr = b.stiffness * dr;
	out.force     = -(R * fr);
	const Vec3 armMidA = b.armA + ua + 0.5 * d, armMidB = b.armB + ub - 0.5 * d;
	out.contactPoint   = xa + armMidA;
	const Vec3   psi   = R.transpose() * rotationVector(Db * Da.conjugate());
	const Vec3   psiE  = psi - plasticRotation(b, 0);
	const double twist = psiE.dot(b.normal0);
	const Vec3   mr    = b.kTwist * twist * b.normal0 + b.kBend * (psiE - twist * b.normal0);
	out.moment         = -(R * mr);
	out.torqueA        = armMidA.cross(-out.force) - out.moment;
	out.torqueB        = armMidB.cross(out.force) + out.moment;
	if constexpr (Full) {
		out.relDisp     = dr;
		out.relRot      = psi;
		out.rotation    = R;
		out.axis        = R * b.normal0;
		out.normalForce = out.force.dot(out.axis) * out.axis;
		out.shearForce  = out.force - out.normalForce;
		out.energy      = 0.5 * dr.dot(fr) + 0.5 * psiE.dot(mr);
	}
}

bool same(const Vec3& a, const Vec3& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * 3) == 0; }
bool same(const Mat3& a, const Mat3& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * 9) == 0; }

// the number of outputs that differ in any bit
template <bool Full>
int differences(const BondResponse& x, const BondResponse& y)
{
	int n = !same(x.force, y.force) + !same(x.torqueA, y.torqueA) + !same(x.torqueB, y.torqueB) + !same(x.moment, y.moment) +
	        !same(x.contactPoint, y.contactPoint);
	if (Full)
		n += !same(x.relDisp, y.relDisp) + !same(x.relRot, y.relRot) + !same(x.rotation, y.rotation) + !same(x.axis, y.axis) +
		     !same(x.normalForce, y.normalForce) + !same(x.shearForce, y.shearForce) + (std::memcmp(&x.energy, &y.energy, sizeof(double)) != 0);
	return n;
}

// a view of the packed Force block, as the LIGGGHTS adapter's ForceView (row-major stiffness map)
struct View {
	Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> stiffness;
	Eigen::Map<const Vec3> armA, armB, normal0;
	double kBend, kTwist;
	explicit View(const double* c)
	    : stiffness(c + history::offset::stiffness), armA(c + history::offset::armA), armB(c + history::offset::armB),
	      normal0(c + history::offset::normal0), kBend(c[history::offset::kBend]), kTwist(c[history::offset::kTwist]) {}
};
} // namespace

TEST(BondEvaluation, ScalarEvaluationIsEigensBitForBit)
{
	std::mt19937 g(2026);
	std::normal_distribution<double> N;
	std::uniform_real_distribution<double> U(0, 1);
	BondMaterial m;
	m.C = CubicConstants{ 221e9, 145e9, 102e9 };
	int diffs = 0, cases = 0, largeAngle = 0;
	for (int t = 0; t < 4000; ++t) {
		const Vec3 xa  = 1e-2 * Vec3(N(g), N(g), N(g));
		const Vec3 dir = Vec3(N(g), N(g), N(g)).normalized();
		const double ra = 4e-4 + 2e-4 * U(g), rb = 4e-4 + 2e-4 * U(g);
		const Vec3 xb = xa + (ra + rb) * dir;
		const Quat Qa = Quat(N(g), N(g), N(g), N(g)).normalized(), Qb = Quat(N(g), N(g), N(g), N(g)).normalized();
		BondRecord r = formBond<BondRecord>(m, m, xa, xb, ra, rb, Qa, Qb);
		// rotations since formation: small (series branch), moderate and large (atan2 branch),
		// and every 50th pair nearly antipodal (the mid-rotation's sign choice)
		const double scale = (t % 3 == 0) ? 1e-4 : (t % 3 == 1) ? 0.05 : 1.5;
		Quat Da(Eigen::AngleAxisd(scale * U(g), Vec3(N(g), N(g), N(g)).normalized()));
		Quat Db(Eigen::AngleAxisd(scale * U(g), Vec3(N(g), N(g), N(g)).normalized()));
		if (t % 50 == 7) Db = Quat(Eigen::AngleAxisd(M_PI - 1e-9 * U(g), Vec3(N(g), N(g), N(g)).normalized())) * Da;
		if (t % 2) Db.coeffs() *= -1; // q and -q
		const Vec3 xbNow = xb + 1e-3 * (ra + rb) * Vec3(N(g), N(g), N(g));
		largeAngle += rotationVector(Db * Da.conjugate()).norm() > 0.02;
		BondResponse a, b;
		// elastic BondState
		const BondState& s = r;
		referenceEvaluate<true>(s, xa, xbNow, Da, Db, a);
		evaluate(s, xa, xbNow, Da, Db, b);
		diffs += differences<true>(a, b);
		referenceEvaluate<false>(s, xa, xbNow, Da, Db, a);
		evaluateForces(s, xa, xbNow, Da, Db, b);
		diffs += differences<false>(a, b);
		// with plastic displacement and rotation
		r.plasticDisp = 1e-4 * (ra + rb) * Vec3(N(g), N(g), N(g));
		r.plasticRot  = 1e-3 * Vec3(N(g), N(g), N(g));
		referenceEvaluate<true>(r, xa, xbNow, Da, Db, a);
		evaluate(r, xa, xbNow, Da, Db, b);
		diffs += differences<true>(a, b);
		// through a view of the packed history (row-major stiffness map)
		std::vector<double> h(history::kDoubles);
		history::pack(r, h.data());
		const View v(h.data());
		referenceEvaluate<false>(v, xa, xbNow, Da, Db, a);
		evaluateForces(v, xa, xbNow, Da, Db, b);
		diffs += differences<false>(a, b);
		cases += 4;
	}
	EXPECT_GT(largeAngle, 1000); // both branches of rotationVector were visited
	EXPECT_EQ(diffs, 0) << "of " << cases << " evaluations";
}
