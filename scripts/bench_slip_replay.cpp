// Replay of one slip step of every bond of a LIGGGHTS snapshot, timed by stage (issue 8 "Speed";
// docs/performance.md "LIGGGHTS slip step by stage"). A benchmark, not a test: built and run by
//     /usr/bin/python3 scripts/bench_liggghts.py --replay
// which runs slip_box.in (the --slip bench's scene, slip_fused yes) to a few steps, dumps every
// atom's Love-Weber stress (fix aniso_bond_stress) and every bond's history (the Force and Slip
// blocks and the fused step's cache), and writes one line per bond: sigma_a (6), sigma_b (6), the
// state table's Force + Slip values (history::kForceDoubles + kSlipDoubles), the cache
// (fusedslip::kDoubles). These are exactly the inputs of the slip step that the next time step
// runs for that bond (crystal_bond::slipStepPacked: the stresses of step n, the rotations D(n)).
// Compiled with LIGGGHTS' flags against this repository's crystal_bond/ (-I<repo>); prints the
// kinds of steps (screened, elastic after resolving, plastic, active systems, face solves per
// plastic step) and ns per bond of each stage, median and interquartile range over blocks.
#include <crystal_bond/history.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace crystal_bond;
namespace o = history::offset;
constexpr int kState = history::kForceDoubles + history::kSlipDoubles;
struct Bond {
	double sa[6], sb[6], hc[kState], fc[fusedslip::kDoubles];
};

// the adapter's mean stress (cohesion_model_aniso_bond.h meanStress: the same expressions)
static Mat3 meanStress(const double* sa, const double* sb)
{
	const double xx = 0.5 * (sa[0] + sb[0]), yy = 0.5 * (sa[1] + sb[1]), zz = 0.5 * (sa[2] + sb[2]);
	const double yz = 0.5 * (sa[3] + sb[3]), xz = 0.5 * (sa[4] + sb[4]), xy = 0.5 * (sa[5] + sb[5]);
	Mat3 m;
	m(0, 0) = xx, m(1, 0) = xy, m(2, 0) = xz;
	m(0, 1) = xy, m(1, 1) = yy, m(2, 1) = yz;
	m(0, 2) = xz, m(1, 2) = yz, m(2, 2) = zz;
	return m;
}

// counts the face solves of the guessed-set projection (slip.hpp detail::guessActiveSet), for the
// statistics only
struct CountingFaces {
	detail::BasisFaces f;
	long*              solves;
	void   solve(const int* idx, int m, const double* sgn, double* v) { ++*solves, f.solve(idx, m, sgn, v); }
	void   prepareCheck(const int* idx, int m, const double* v) { f.prepareCheck(idx, m, v); }
	double shear(int j) const { return f.shear(j); }
	bool   reachable(const int* idx, int m, const double* sgn) const { return f.reachable(idx, m, sgn); }
};

static double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
volatile double sink;

int main(int argc, char** argv)
{
	std::vector<Bond> bonds;
	for (int f = 1; f < argc; ++f) {
		std::ifstream in(argv[f]);
		if (!in) {
			fprintf(stderr, "cannot read %s\n", argv[f]);
			return 2;
		}
		std::string line;
		while (std::getline(in, line)) {
			std::istringstream is(line);
			Bond b;
			for (double& x : b.sa) is >> x;
			for (double& x : b.sb) is >> x;
			for (double& x : b.hc) is >> x;
			for (double& x : b.fc) is >> x;
			if (!is) {
				fprintf(stderr, "%s: a line with fewer than %d values\n", argv[f], 12 + kState + fusedslip::kDoubles);
				return 2;
			}
			if (b.hc[o::layout] != kLayoutVersion || !(b.hc[o::tau0] > 0) || b.fc[fusedslip::grain] <= 0 || b.hc[o::hardeningLaw] != 0) {
				fprintf(stderr, "%s: this replay takes slipping one-grain bonds (cache made), perfect plasticity, layout %g\n", argv[f], kLayoutVersion);
				return 2;
			}
			bonds.push_back(b);
		}
	}
	const int n = static_cast<int>(bonds.size());
	if (n == 0) return 2;
	std::vector<Mat3> S(n), R(n);
	for (int k = 0; k < n; ++k) {
		S[k] = meanStress(bonds[k].sa, bonds[k].sb);
		R[k] = midRotationMatrix(history::unpackQuat(bonds[k].hc + o::rotA), history::unpackQuat(bonds[k].hc + o::rotB));
	}
	const CubicConstants cc{ bonds[0].hc[o::crystalConstants], bonds[0].hc[o::crystalConstants + 1], bonds[0].hc[o::crystalConstants + 2] };
	SlipBasis&           basis = crystalSlipBasis(cc);
	// kinds of steps
	int  screened = 0, plastic = 0, active = 0;
	long solves   = 0;
	std::vector<BasisTrial> tr(n);
	for (int k = 0; k < n; ++k) {
		Bond         w  = bonds[k];
		const double tc = w.hc[o::tau0];
		if (belowAnySchmidLimit(S[k], tc)) {
			++screened;
			continue;
		}
		Mat3 Qa;
		history::detail::get(w.fc + fusedslip::Qa, Qa);
		resolveTrial(basis, rotatedStressVoigt(S[k], R[k] * Qa), tr[k]);
		const SlipProjection p = slipStepPacked(w.hc, w.fc, S[k], R[k], false);
		if (p.elastic) continue;
		++plastic, active += p.active;
		CountingFaces    cf{ detail::BasisFaces{ basis, tr[k].tau, tc }, &solves };
		detail::GuessedSet g;
		if (!detail::guessActiveSet(cf, tr[k].tau, basis.set.n, tc, 0, g)) solves += 1000000; // (the full solver: shown as a huge count)
	}
	printf("%d bonds: %d screened elastic (frame-free bound), %d elastic after resolving, %d plastic (mean %.2f active systems, "
	       "%.3f face solves per plastic step)\n",
	       n, screened, n - screened - plastic, plastic, plastic ? double(active) / plastic : 0.0, plastic ? double(solves) / plastic : 0.0);
	// timed stages, blocks of reps passes over all bonds
	const int                 reps = 100, blocks = 15;
	std::vector<Bond>         work = bonds;
	std::vector<double>       tFull, tAdapter, tPrep, tW, tRot, tRes, tProj;
	double                    acc = 0;
	auto timed = [&](std::vector<double>& out, auto&& body) {
		const double t0 = now();
		for (int r = 0; r < reps; ++r)
			for (int k = 0; k < n; ++k) body(k);
		out.push_back((now() - t0) / (double(reps) * n));
	};
	for (int blk = 0; blk < blocks; ++blk) {
		// the whole slip step of state.hpp (the evolving values restored first: 4 copies)
		timed(tFull, [&](int k) {
			Bond& w = work[k];
			for (int i = 0; i < 3; ++i) w.hc[o::plasticDisp + i] = bonds[k].hc[o::plasticDisp + i];
			w.hc[o::slipGamma] = bonds[k].hc[o::slipGamma];
			acc += slipStepPacked(w.hc, w.fc, S[k], R[k], false).dGammaSum;
		});
		// what the adapter makes for it: the mean stress and the mid-rotation
		timed(tAdapter, [&](int k) {
			const Mat3 s = meanStress(bonds[k].sa, bonds[k].sb);
			const Mat3 q = midRotationMatrix(history::unpackQuat(bonds[k].hc + o::rotA), history::unpackQuat(bonds[k].hc + o::rotB));
			acc += s(0, 1) + q(1, 2);
		});
		// the preparation of the projection: screen, W = R Qa, W^T sigma W, the 12 resolved shears
		timed(tPrep, [&](int k) {
			if (belowAnySchmidLimit(S[k], bonds[k].hc[o::tau0])) return;
			Mat3 Qa;
			history::detail::get(bonds[k].fc + fusedslip::Qa, Qa);
			resolveTrial(basis, rotatedStressVoigt(S[k], R[k] * Qa), tr[k]);
			acc += tr[k].tmax;
		});
		timed(tW, [&](int k) {
			Mat3 Qa;
			history::detail::get(bonds[k].fc + fusedslip::Qa, Qa);
			const Mat3 W = R[k] * Qa;
			acc += W(1, 2) + W(0, 0);
		});
		timed(tRot, [&](int k) {
			const Vec6 v = rotatedStressVoigt(S[k], R[k]);
			acc += v[3] + v[0];
		});
		timed(tRes, [&](int k) {
			Vec6 v;
			v << S[k](0, 0), S[k](1, 1), S[k](2, 2), S[k](1, 2), S[k](0, 2), S[k](0, 1);
			BasisTrial t;
			resolveTrial(basis, v, t);
			acc += t.tmax;
		});
		// the projection of slip.hpp on the resolved trial (elastic trials return at once)
		timed(tProj, [&](int k) {
			Hardening h;
			h.tau0 = bonds[k].hc[o::tau0];
			acc += slipReturn(tr[k], basis, h, bonds[k].hc[o::slipGamma], false, 0).dGammaSum;
		});
	}
	sink = acc;
	auto q = [](std::vector<double> v, double f) {
		std::sort(v.begin(), v.end());
		return 1e9 * v[static_cast<size_t>(f * (v.size() - 1) + 0.5)];
	};
	auto line = [&](const char* what, const std::vector<double>& v) {
		printf("  %-78s %7.1f [IQR %.1f-%.1f]\n", what, q(v, 0.5), q(v, 0.25), q(v, 0.75));
	};
	printf("ns per bond, median [interquartile range] over %d blocks of %d passes:\n", blocks, reps);
	line("slip step (state.hpp slipStepPacked, incl. restoring 4 values)", tFull);
	line("  its preparation: screen, W = R Qa, W^T sigma W, 12 resolved shears", tPrep);
	line("    of which W = R Qa", tW);
	line("    of which W^T sigma W (rotatedStressVoigt)", tRot);
	line("    of which the 12 resolved shears (slip.hpp resolveTrial)", tRes);
	line("  the projection (slip.hpp slipReturn on the resolved trial)", tProj);
	line("adapter: mean stress of the two atoms + mid-rotation matrix", tAdapter);
	return 0;
}
