// Micro-benchmark of crystal_bond::evaluate (prints ns per bond evaluation; not a test).
#include <crystal_bond/bond.hpp>

#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

using namespace crystal_bond;

int main()
{
	std::mt19937                     g(1);
	std::normal_distribution<double> N;
	BondMaterial                     m;
	m.C = { 46e9, 0, 141e9 };
	const int              n = 20000;
	std::vector<BondState> b(n);
	std::vector<Vec3>      xa(n), xb(n);
	std::vector<Quat>      Da(n), Db(n);
	for (int i = 0; i < n; ++i) {
		Vec3 d = Vec3(N(g), N(g), N(g)).normalized();
		xa[i]  = Vec3(N(g), N(g), N(g)) * 1e-2;
		xb[i]  = xa[i] + 2e-3 * d;
		b[i]   = formBond(m, m, xa[i], xb[i], 1e-3, 1e-3, Quat(N(g), N(g), N(g), N(g)), Quat(N(g), N(g), N(g), N(g)));
		xb[i] += Vec3(N(g), N(g), N(g)) * 1e-7;
		Da[i] = Quat(Eigen::AngleAxisd(1e-4 * N(g), Vec3(N(g), N(g), N(g)).normalized()));
		Db[i] = Quat(Eigen::AngleAxisd(1e-4 * N(g), Vec3(N(g), N(g), N(g)).normalized()));
	}
	for (bool full : { true, false }) {
		BondResponse r;
		double       sink = 0, best = 1e30;
		for (int rep = 0; rep < 7; ++rep) {
			auto t0 = std::chrono::steady_clock::now();
			for (int k = 0; k < 25; ++k)
				for (int i = 0; i < n; ++i) {
					if (full) evaluate(b[i], xa[i], xb[i], Da[i], Db[i], r);
					else
						evaluateForces(b[i], xa[i], xb[i], Da[i], Db[i], r);
					sink += r.force.x() + r.torqueA.y();
				}
			double ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / (25.0 * n);
			best      = std::min(best, ns);
		}
		std::printf("crystal_bond::%s: %.1f ns per bond (best of 7; checksum %g)\n", full ? "evaluate" : "evaluateForces", best, sink);
	}
}
