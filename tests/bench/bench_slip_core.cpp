// Micro-benchmark of the core's slip step (issue 8 "Speed"; figures, not a test: run by hand,
// docs/performance.md "Cheaper slip step in the core"):
//     build/tests/core/bench_slip_core [bonds per case] [rounds]
// Bonds of a slipping crystal in uniaxial tension just past yield, one case at a time: one-grain
// bonds loaded along the crystal's [001], [011], [111], [123] and random axes, and
// grain-boundary bonds (two random grains, random axis). Each bond: a random grain orientation
// and branch, a mid-rotation within 1e-3 rad of the identity, a global-frame stress
// sigma = s (d (x) d) + noise, s = f tau_c / m (m the largest Schmid factor, f = 1 + 10^U(-4, -1.5)),
// isotropic noise 3e-4 of s (what splits the tied systems of <001> and <111> as a real crystal's
// stress does). Two hardening laws: perfect (tau0 86.4 MPa) and Voce with the 600 C polycrystal's
// parameters (86.4 / 1080 / 358 MPa, calibration/params/ni_600C_plastic.json), accumulated slip
// Gamma0 uniform in [0, 0.5].
// Timed per bond (ns), the current core against main's (tests/bench/slip_head_ref.hpp, the same
// code as main at 86553cc, compiled into this process), interleaved block by block with the
// order alternating, so the load of a shared machine cancels in the ratios (thread CPU time):
//   screen      belowAnySchmidLimit (the frame-free elastic screen: unchanged, for scale)
//   resolution  the stress into the crystal frame and its 12 resolved shears
//   projection  slipReturn on the resolved trial (hardening included)
//   step        the engines' whole slip step of a bond: the one of state.hpp slipStep (LIGGGHTS)
//               after the screen, i.e. rotation + crystalFrameSlipStep, or grainBoundarySlipStep
//   yade step   bondSlipStep on the reference-frame stress (what YADE's AnisoBondSlip calls)
//   yade1       the yade step from the global stress with the rotation in one sandwich
//               (bondSlipStepGlobal, slip_pending.hpp) against 86553cc's two-stage rotation
//   warm        step, warm-started on the set the bond's step ended on at 0.999 of its load (its
//               previous step; LIGGGHTS slip_warm_start), each core with its own keys
// Printed: per case, ns per bond old / new (the best of the rounds) and the median [min-max] of
// the per-round new/old ratios; the path counts (systems active, full Lawson-Hanson solves); the
// largest difference of the new step's d_p and Gamma from main's, relative to the step's elastic
// strain |sigma|/C44 (times |l0| for d_p), as the core test asserts.
#include "slip_head_ref.hpp"

#include <crystal_bond/slip_pending.hpp>

#include <algorithm>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

using namespace crystal_bond;
namespace mr = crystal_bond::head_ref;

namespace {
const CubicConstants kNi{ 221e9, 145e9, 102e9 }; // Ni 600 C (data/reference.toml), the core tests' constants

struct Bond {
	Mat3   sigma; // global frame
	Mat3   R;     // mid-rotation
	Mat3   Qa, Qb;
	Vec3   l0;
	double Gamma0;
};

Mat3 randomRotation(std::mt19937& g)
{
	std::normal_distribution<double> N;
	return Quat(N(g), N(g), N(g), N(g)).normalized().toRotationMatrix();
}

// case k: 0..3 the axes [001] [011] [111] [123], 4 random axis, 5 grain boundary
std::vector<Bond> makeBonds(int k, int n, const Hardening& h, std::mt19937& g)
{
	std::normal_distribution<double>       N;
	std::uniform_real_distribution<double> U(0, 1);
	const Vec3                             ax[4] = { Vec3(0, 0, 1), Vec3(0, 1, 1), Vec3(1, 1, 1), Vec3(1, 2, 3) };
	std::vector<Bond>                      b(n);
	for (Bond& x : b) {
		x.Qa = randomRotation(g);
		x.Qb = k == 5 ? randomRotation(g) : x.Qa;
		x.R  = Mat3(Eigen::AngleAxisd(1e-3 * U(g), Vec3(N(g), N(g), N(g)).normalized()));
		x.l0 = 2e-4 * Vec3(N(g), N(g), N(g)).normalized();
		x.Gamma0 = h.law == HardeningLaw::Perfect ? 0 : 0.5 * U(g);
		const Vec3   dc = k < 4 ? ax[k].normalized() : Vec3(N(g), N(g), N(g)).normalized(); // crystal frame (grain a)
		const double m  = k == 5 ? 0.4 : maxSchmidFactor(dc);
		const double s  = (1 + std::pow(10.0, -4 + 2.5 * U(g))) * h.tauC(x.Gamma0) / m;
		const Vec3   d  = x.R * x.Qa * dc; // global frame
		Mat3         noise;
		for (int i = 0; i < 3; ++i)
			for (int j = 0; j <= i; ++j) noise(i, j) = noise(j, i) = N(g);
		x.sigma = s * (d * d.transpose() + 3e-4 * noise);
	}
	return b;
}

// the thread's CPU time (ns): a block preempted by other jobs on a shared machine is not charged
double now()
{
	timespec ts;
	clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
	return 1e9 * ts.tv_sec + ts.tv_nsec;
}

double median(std::vector<double> v)
{
	std::sort(v.begin(), v.end());
	return v.empty() ? 0 : v[v.size() / 2];
}

volatile double gSink = 0;
} // namespace

int main(int argc, char** argv)
{
	const int n      = argc > 1 ? std::atoi(argv[1]) : 2000;
	const int rounds = argc > 2 ? std::atoi(argv[2]) : 7;
	const char* names[6] = { "[001]", "[011]", "[111]", "[123]", "random", "grain boundary" };
	std::mt19937 g(2026);
	Hardening    perfect;
	perfect.tau0 = 86.4e6;
	Hardening voce;
	voce.law    = HardeningLaw::Voce;
	voce.tau0   = 86.4e6;
	voce.h0     = 1080e6;
	voce.tauSat = 358e6;
	std::printf("bench_slip_core: %d bonds per case, %d interleaved rounds; ns per bond, old (main 86553cc) / new; new/old per round, median [min-max]\n",
	            n, rounds);
	for (const Hardening* hp : { &perfect, &voce }) {
		const Hardening& h = *hp;
		std::printf("\nhardening %s\n", h.law == HardeningLaw::Perfect ? "perfect (tau0 86.4 MPa)" : "voce (86.4 / 1080 / 358 MPa, Gamma0 in [0, 0.5])");
		std::printf("%-15s %-8s %17s %24s %6s %9s %9s %9s\n", "case", "phase", "old / new ns", "new/old", "act", "LH old", "LH new", "diff");
		for (int k = 0; k < 6; ++k) {
			const std::vector<Bond> b  = makeBonds(k, n, h, g);
			const bool              gb = k == 5;
			SlipBasis&              nb = crystalSlipBasis(kNi);
			mr::SlipBasis&          ob = mr::crystalSlipBasis(kNi);
			// inputs of the later phases, made once (their own cost is timed in the phases before)
			std::vector<Vec6>           sc(n);
			std::vector<BasisTrial>     tn(n);
			std::vector<mr::BasisTrial> to(n);
			for (int i = 0; i < n; ++i) {
				sc[i] = rotatedStressVoigt(b[i].sigma, b[i].R * b[i].Qa);
				resolveTrial(nb, sc[i], tn[i]);
				mr::resolveTrial(ob, sc[i], to[i]);
			}
			// the warm start (LIGGGHTS slip_warm_start): the set each bond's step ended on at 0.999
			// of its load, as its previous step would have left it
			std::vector<uint64_t> warmN(n), warmO(n);
			if (!gb)
				for (int i = 0; i < n; ++i) {
					SlipBondState     sn{ Vec3::Zero(), b[i].Gamma0 };
					mr::SlipBondState so{ Vec3::Zero(), b[i].Gamma0 };
					warmN[i] = crystalFrameSlipStep(sn, 0.999 * sc[i], b[i].Qa, nb, h, b[i].l0).set;
					warmO[i] = mr::crystalFrameSlipStep(so, 0.999 * sc[i], b[i].Qa, ob, h, b[i].l0).set;
				}
			// correctness of the whole step against main's, and the path counts
			double dDp = 0, dG = 0, act = 0;
			long   lhOld = 0, lhNew = 0, plastic = 0;
			for (int i = 0; i < n; ++i) {
				SlipBondState     sn{ Vec3::Zero(), b[i].Gamma0 };
				mr::SlipBondState so{ Vec3::Zero(), b[i].Gamma0 };
				SlipProjection     pn;
				mr::SlipProjection po;
				if (gb) {
					const Mat3 sr = b[i].R.transpose() * b[i].sigma * b[i].R;
					pn            = grainBoundarySlipStep(sn, sr, b[i].Qa, b[i].Qb, kNi, h, b[i].l0);
					po            = mr::grainBoundarySlipStep(so, sr, b[i].Qa, b[i].Qb, kNi, h, b[i].l0);
				} else {
					pn = crystalFrameSlipStep(sn, sc[i], b[i].Qa, nb, h, b[i].l0);
					po = mr::crystalFrameSlipStep(so, sc[i], b[i].Qa, ob, h, b[i].l0);
				}
				if (po.elastic) continue;
				++plastic;
				act += po.active;
				lhOld += po.set == 0, lhNew += pn.set == 0;
				const double eel = b[i].sigma.norm() / kNi.C44;
				dDp              = std::max(dDp, (sn.plasticDisp - so.plasticDisp).norm() / (eel * b[i].l0.norm()));
				dG               = std::max(dG, std::abs(sn.Gamma - so.Gamma) / eel);
			}
			// the timed phases: 0 resolution, 1 projection, 2 step, 3 yade step (screen separately)
			const char* phase[7] = { "screen", "resolve", "project", "step", "yade", "warm", "yade1" };
			for (int ph = 0; ph < 7; ++ph) {
				if (gb && (ph == 1 || ph == 2 || ph == 5)) continue; // grain-boundary bonds: no prepared basis (step only)
				std::vector<double> tOld, tNew, ratio;
				for (int r = 0; r < rounds; ++r) {
					double t[2];
					for (int o = 0; o < 2; ++o) {
						const bool newCore = (o + r) % 2 == 0; // alternate which goes first
						double     sink    = 0;
						const double t0 = now();
						for (int i = 0; i < n; ++i) {
							const Bond& x = b[i];
							switch (ph) {
								case 0: sink += belowAnySchmidLimit(x.sigma, h.tauC(x.Gamma0)); break;
								case 1: {
									if (newCore) {
										BasisTrial tr;
										resolveTrial(nb, rotatedStressVoigt(x.sigma, x.R * x.Qa), tr);
										sink += tr.tmax;
									} else {
										mr::BasisTrial tr;
										mr::resolveTrial(ob, mr::rotatedStressVoigt(x.sigma, x.R * x.Qa), tr);
										sink += tr.tmax;
									}
									break;
								}
								case 2:
									sink += newCore ? slipReturn(tn[i], nb, h, x.Gamma0, false).dGammaSum
									                : mr::slipReturn(to[i], ob, h, x.Gamma0, false).dGammaSum;
									break;
								case 3: {
									if (newCore) {
										SlipBondState st{ Vec3::Zero(), x.Gamma0 };
										if (gb) grainBoundarySlipStep(st, x.R.transpose() * x.sigma * x.R, x.Qa, x.Qb, kNi, h, x.l0);
										else
											crystalFrameSlipStep(st, rotatedStressVoigt(x.sigma, x.R * x.Qa), x.Qa, nb, h, x.l0);
										sink += st.plasticDisp[0] + st.Gamma;
									} else {
										mr::SlipBondState st{ Vec3::Zero(), x.Gamma0 };
										if (gb) mr::grainBoundarySlipStep(st, x.R.transpose() * x.sigma * x.R, x.Qa, x.Qb, kNi, h, x.l0);
										else
											mr::crystalFrameSlipStep(st, mr::rotatedStressVoigt(x.sigma, x.R * x.Qa), x.Qa, ob, h, x.l0);
										sink += st.plasticDisp[0] + st.Gamma;
									}
									break;
								}
								case 5: { // step, warm-started on the previous step's set (both cores)
									if (newCore) {
										SlipBondState st{ Vec3::Zero(), x.Gamma0 };
										crystalFrameSlipStep(st, rotatedStressVoigt(x.sigma, x.R * x.Qa), x.Qa, nb, h, x.l0, warmN[i]);
										sink += st.plasticDisp[0] + st.Gamma;
									} else {
										mr::SlipBondState st{ Vec3::Zero(), x.Gamma0 };
										mr::crystalFrameSlipStep(st, mr::rotatedStressVoigt(x.sigma, x.R * x.Qa), x.Qa, ob, h, x.l0, warmO[i]);
										sink += st.plasticDisp[0] + st.Gamma;
									}
									break;
								}
								case 6: { // YADE's step with the rotation in one sandwich (new: bondSlipStepGlobal) against 86553cc's two-stage one
									if (newCore) {
										SlipBondState st{ Vec3::Zero(), x.Gamma0 };
										bondSlipStepGlobal(st, x.sigma, x.R, x.Qa, x.Qb, !gb, kNi, h, x.l0);
										sink += st.plasticDisp[0] + st.Gamma;
									} else {
										const Mat3        sr = x.R.transpose() * x.sigma * x.R;
										mr::SlipBondState st{ Vec3::Zero(), x.Gamma0 };
										mr::bondSlipStep(st, sr, x.Qa, x.Qb, !gb, kNi, h, x.l0);
										sink += st.plasticDisp[0] + st.Gamma;
									}
									break;
								}
								case 4: {
									const Mat3 sr = x.R.transpose() * x.sigma * x.R;
									if (newCore) {
										SlipBondState st{ Vec3::Zero(), x.Gamma0 };
										bondSlipStep(st, sr, x.Qa, x.Qb, kNi, h, x.l0);
										sink += st.plasticDisp[0] + st.Gamma;
									} else {
										mr::SlipBondState st{ Vec3::Zero(), x.Gamma0 };
										mr::bondSlipStep(st, sr, x.Qa, x.Qb, kNi, h, x.l0);
										sink += st.plasticDisp[0] + st.Gamma;
									}
									break;
								}
							}
						}
						t[newCore] = (now() - t0) / n;
						gSink      = gSink + sink;
					}
					tOld.push_back(t[0]), tNew.push_back(t[1]), ratio.push_back(t[1] / t[0]);
				}
				const double lo = *std::min_element(ratio.begin(), ratio.end()), hi = *std::max_element(ratio.begin(), ratio.end());
				char         tm[64], rt[64];
				std::snprintf(tm, sizeof tm, "%.1f / %.1f", *std::min_element(tOld.begin(), tOld.end()), *std::min_element(tNew.begin(), tNew.end()));
				std::snprintf(rt, sizeof rt, "%.3f [%.3f-%.3f]", median(ratio), lo, hi);
				if (ph == 0)
					std::printf("%-15s %-8s %17s %24s %6.2f %4ld/%-4ld %9ld %9.1e\n", names[k], phase[ph], tm, rt, plastic ? act / plastic : 0.0, lhOld,
					            plastic, lhNew, std::max(dDp, dG));
				else
					std::printf("%-15s %-8s %17s %24s\n", "", phase[ph], tm, rt);
			}
		}
	}
	std::printf("\n(act: systems active in main's projection, mean over plastic bonds; LH: full Lawson-Hanson solves / plastic bonds; diff: largest "
	            "|d_p new - old| / (|sigma|/C44 |l0|) or |Gamma new - old| / (|sigma|/C44))\n");
	return gSink == 12345.678; // keep the sums
}
