/* fix aniso_bond/volumetric -- the many-body volumetric term of crystal_bond/volumetric.hpp
   (issue 11, item 1) for the aniso_bond cohesion model. Header-only; part of crystal-dem,
   not of LIGGGHTS.

   Why: pairwise bonds cannot give nickel's positive Cauchy pressure (C12 > C44); the term
   E_i = 1/2 lambdaV V_i (ln J_i)^2 (J_i from the least-squares deformation gradient of
   particle i's bond vectors) adds lambdaV sum(V_i)/V to C11 and C12 and nothing to C44
   (docs/theory.md). The same term as YADE's AnisoBondVolumetric: this fix only gathers the
   bond vectors, calls crystal_bond::prepareVolumetricSite / evaluateVolumetricSite and
   scatters the forces. No physics here.

   Syntax (after pair_style gran ... cohesion aniso_bond):
     fix ID all aniso_bond/volumetric lambdaV <Pa> [volume_factor f]
       lambdaV        >= 0, the bulk-like modulus of the term [Pa]
       volume_factor  V_i = f 4/3 pi r_i^3 (default 1; the RVE uses 1 / solid fraction so
                      that sum V_i = box volume)
     f_ID is the term's energy [J] (LIGGGHTS' compute pe does not add it)

   How (LIGGGHTS side):
   * Sites: the bonds of each owned atom are read from the pair's neighbour list and contact
     history (again after every neighbour-list rebuild, at the setup of a run, and whenever
     the intact bonds in the list change; otherwise the sites and their A^-1 l0_j are kept) (flag 1 = intact bond; reference vector
     l0 = x_b - x_a at formation = armA - armB of the bond state, a = lower tag). With newton
     off every processor lists every bond of its own atoms, including those to ghosts (the
     periodic image a bond uses is the neighbour-list entry itself). Entries are sorted by
     partner tag, so a site is the same numbers under any processor layout. Bonds that broke
     drop out at the next force evaluation (YADE rebuilds its sites on a bond-generation change);
     nothing is stored, so restart needs nothing beyond the pair's history.
   * Forces on ghost neighbours go to a per-atom buffer that is reverse-communicated to the
     owners (also for periodic images under -np 1), then added to f.
   * Virial: sum over sites of l_j (x) f_j (= sum_k x_k f_k for the site's forces), tallied by
     the site's owner; compute pressure (with 'virial' or 'fix') includes it.
   * Time-step bound: the aniso_bond model calls addFrequencyBound() in each of its bound
     passes (setup of a run, formation), before it reduces the Gershgorin rows: the term's rows
     (crystal_bond::accumulateVolumetricFrequencyBound, neighbours' rows reverse-communicated)
     are added per atom to the bonds' rows, as YADE's AnisoBondGuard does.
   * Refused: no aniso_bond pair style, lambdaV < 0 or not finite, volume_factor <= 0, a
     material with reformDistance > 0 (a re-formed bond's reference would change: YADE's
     AnisoBondVolumetric keeps per-site references across re-formings, docs/theory.md; this fix
     does not yet),
     an inverted site (det F <= 0). */

#ifdef FIX_CLASS

FixStyle(aniso_bond/volumetric,FixAnisoBondVolumetric)

#else

#ifndef LMP_FIX_ANISO_BOND_VOLUMETRIC_H
#define LMP_FIX_ANISO_BOND_VOLUMETRIC_H

#include <crystal_bond/state.hpp>
#include <crystal_bond/volumetric.hpp>

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "lmptype.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"
#include "pair_gran.h"

#include <mpi.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace LAMMPS_NS {

class FixAnisoBondVolumetric : public Fix {
public:
	FixAnisoBondVolumetric(class LAMMPS* lmp, int narg, char** arg) : Fix(lmp, narg, arg)
	{
		bool haveLambda = false;
		for (int k = 3; k < narg; k += 2) {
			if (k + 1 >= narg) error->all(FLERR, ("fix aniso_bond/volumetric: keyword '" + std::string(arg[k]) + "' needs a value").c_str());
			const std::string key = arg[k];
			if (key == "lambdaV") { lambdaV_ = number(arg[k + 1], "lambdaV"); haveLambda = true; }
			else if (key == "volume_factor") volumeFactor_ = number(arg[k + 1], "volume_factor");
			else error->all(FLERR, ("fix aniso_bond/volumetric: unknown keyword '" + key + "' (lambdaV volume_factor)").c_str());
		}
		if (!haveLambda) error->all(FLERR, "fix aniso_bond/volumetric needs lambdaV <Pa>: fix ID all aniso_bond/volumetric lambdaV 1.36e11 [volume_factor f]");
		try {
			crystal_bond::validateVolumetric(lambdaV_, volumeFactor_, "fix aniso_bond/volumetric");
		} catch (const std::invalid_argument& e) {
			error->all(FLERR, e.what());
		}
		scalar_flag    = 1; // the term's energy [J]
		global_freq    = 1;
		extscalar      = 1;
		virial_flag    = 1;
		comm_reverse   = 3;
	}

	int setmask() { return FixConst::POST_FORCE; }

	// the aniso_bond model (cohesion_model_aniso_bond.h, connectToProperties) attaches with its
	// contact-history offset at every init; a run without it is refused
	void attach(int histOffset) { histOffset_ = histOffset; attached_ = true; }

	void init()
	{
		if (!attached_ || !dynamic_cast<PairGran*>(force->pair))
			error->all(FLERR, "fix aniso_bond/volumetric needs pair_style gran ... cohesion aniso_bond (the bonds are its contact history)");
	}

	void setup(int vflag) { post_force(vflag); }

	void post_force(int vflag)
	{
		if (vflag) v_setup(vflag);
		else evflag = 0;
		refresh();
		const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
		buf_.assign(3 * static_cast<size_t>(nall), 0.0);
		double** x = atom->x;
		double   e = 0, w[6] = { 0, 0, 0, 0, 0, 0 };
		for (const Site& st : cache_) {
			const int                 i = st.i;
			const std::vector<Entry>& s = sites_[i];
			l_.resize(s.size());
			for (size_t k = 0; k < s.size(); ++k) l_[k] = vec(x[s[k].j]) - vec(x[i]);
			crystal_bond::VolumetricResult r;
			try {
				r = crystal_bond::evaluateVolumetricSite(l_, st.g, st.coeff, f_);
			} catch (const std::exception& ex) {
				char msg[400];
				snprintf(msg, sizeof(msg), "fix aniso_bond/volumetric, atom %d: %s", atom->tag[i], ex.what());
				error->one(FLERR, msg);
			}
			e += r.energy;
			crystal_bond::Vec3 sum = crystal_bond::Vec3::Zero();
			for (size_t k = 0; k < s.size(); ++k) {
				double* b = &buf_[3 * static_cast<size_t>(s[k].j)];
				for (int c = 0; c < 3; ++c) b[c] += f_[k][c];
				sum += f_[k];
				w[0] += l_[k][0] * f_[k][0]; w[1] += l_[k][1] * f_[k][1]; w[2] += l_[k][2] * f_[k][2];
				w[3] += l_[k][0] * f_[k][1]; w[4] += l_[k][0] * f_[k][2]; w[5] += l_[k][1] * f_[k][2];
			}
			for (int c = 0; c < 3; ++c) buf_[3 * static_cast<size_t>(i) + c] -= sum[c];
		}
		mode_ = kForces;
		comm->reverse_comm_fix(this);
		double** f = atom->f;
		for (int i = 0; i < nlocal; ++i)
			for (int c = 0; c < 3; ++c) f[i][c] += buf_[3 * static_cast<size_t>(i) + c];
		energyLocal_ = e;
		if (evflag && vflag_global)
			for (int c = 0; c < 6; ++c) virial[c] += w[c];
	}

	double compute_scalar()
	{
		double all = 0;
		MPI_Allreduce(&energyLocal_, &all, 1, MPI_DOUBLE, MPI_SUM, world);
		return all;
	}

	// Gershgorin rows of the term added to the translational rows (index 2 k) of the local
	// atoms. Collective (every processor's pair calls it in the same pass).
	void addFrequencyBound(std::vector<double>& rows)
	{
		gather();
		const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
		buf_.assign(3 * static_cast<size_t>(nall), 0.0);
		std::vector<double>  ismNb;
		std::vector<double*> rowNb;
		for (int i = 0; i < nlocal; ++i) {
			if (!prepare(i)) continue;
			ismNb.clear();
			rowNb.clear();
			for (const Entry& n : sites_[i]) {
				ismNb.push_back(ism(n.j));
				rowNb.push_back(&buf_[3 * static_cast<size_t>(n.j)]);
			}
			crystal_bond::accumulateVolumetricFrequencyBound(g_, coeff(i), ism(i), ismNb, buf_[3 * static_cast<size_t>(i)], rowNb);
		}
		mode_ = kRows;
		comm->reverse_comm_fix(this);
		for (int i = 0; i < nlocal && 2 * static_cast<size_t>(i) < rows.size(); ++i) rows[2 * static_cast<size_t>(i)] += buf_[3 * static_cast<size_t>(i)];
	}

	int pack_reverse_comm(int n, int first, double* buf)
	{
		const int m = mode_ == kForces ? 3 : 1;
		for (int k = 0; k < n; ++k)
			for (int c = 0; c < m; ++c) buf[m * k + c] = buf_[3 * static_cast<size_t>(first + k) + c];
		return m;
	}

	void unpack_reverse_comm(int n, int* list, double* buf)
	{
		const int m = mode_ == kForces ? 3 : 1;
		for (int k = 0; k < n; ++k)
			for (int c = 0; c < m; ++c) buf_[3 * static_cast<size_t>(list[k]) + c] += buf[m * k + c];
	}

	double memory_usage() { return 0; }

private:
	struct Entry {
		int                tag; // partner's tag (sort key: the same order under any layout)
		int                j;   // partner's local index (owned or ghost image) in this pass
		crystal_bond::Vec3 l0;  // x_j - x_i at formation
	};
	enum Mode { kForces, kRows };
	double                          lambdaV_ = 0, volumeFactor_ = 1;
	int                             histOffset_ = 0;
	bool                            attached_   = false;
	Mode                            mode_       = kForces;
	double                          energyLocal_ = 0;
	std::vector<std::vector<Entry>> sites_;
	std::vector<double>             buf_;
	std::vector<crystal_bond::Vec3> l0_, g_, l_, f_;

	static crystal_bond::Vec3 vec(const double* v) { return crystal_bond::Vec3(v[0], v[1], v[2]); }

	double number(const char* s, const char* what)
	{
		char*        end = nullptr;
		const double v   = strtod(s, &end);
		if (end == s || *end != '\0' || !std::isfinite(v))
			error->all(FLERR, (std::string("fix aniso_bond/volumetric: value of ") + what + " is not a finite number: '" + s + "'").c_str());
		return v;
	}

	double coeff(int i) const
	{
		const double r = atom->radius[i];
		return lambdaV_ * volumeFactor_ * 4.0 / 3.0 * M_PI * r * r * r;
	}

	double ism(int k) const
	{
		const double m = atom->rmass ? atom->rmass[k] : atom->mass[atom->type[k]];
		return 1.0 / std::sqrt(m);
	}

	// g_ of site i (false: fewer than 3 non-coplanar bonds, no term, as in YADE)
	bool prepare(int i)
	{
		const std::vector<Entry>& s = sites_[i];
		l0_.resize(s.size());
		for (size_t k = 0; k < s.size(); ++k) l0_[k] = s[k].l0;
		return crystal_bond::prepareVolumetricSite(l0_, g_);
	}

	// sites with their g_j = A^-1 l0_j, rebuilt only when the bonds seen may have changed: a
	// neighbour-list rebuild (indices change), the setup of a run, or a change of the intact
	// bonds in the list (formation, breakage: a count and an index checksum over the flags,
	// read every step). Otherwise the cached sites are exact: l0 is fixed at formation.
	struct Site {
		int                             i;
		double                          coeff;
		std::vector<crystal_bond::Vec3> g;
	};
	std::vector<Site> cache_;
	bigint            cacheBuilds_ = -1;
	double            cacheSig_[2] = { -1, -1 };

	void refresh()
	{
		double sig[2] = { 0, 0 };
		signature(sig);
		if (!update->setupflag && cacheBuilds_ == neighbor->ncalls && sig[0] == cacheSig_[0] && sig[1] == cacheSig_[1]) return;
		cacheBuilds_ = neighbor->ncalls;
		cacheSig_[0] = sig[0];
		cacheSig_[1] = sig[1];
		gather();
		cache_.clear();
		for (int i = 0; i < atom->nlocal; ++i) {
			if (!prepare(i)) continue;
			cache_.push_back({ i, coeff(i), g_ });
		}
	}

	// count and index checksum of the intact bonds in the neighbour list (local to this rank)
	void signature(double* sig)
	{
		PairGran*  pg   = static_cast<PairGran*>(force->pair);
		NeighList* list = pg->list;
		NeighList* hl   = pg->listgranhistory;
		if (!list || !hl) return;
		const int dnum = pg->dnum();
		for (int ii = 0; ii < list->inum; ++ii) {
			const int     i    = list->ilist[ii];
			const double* hall = hl->firstdouble[i];
			if (!hall) continue;
			for (int jj = 0; jj < list->numneigh[i]; ++jj)
				if (hall[static_cast<size_t>(jj) * dnum + histOffset_] == 1.0) {
					sig[0] += 1;
					sig[1] += static_cast<double>(i + 1) * static_cast<double>((list->firstneigh[i][jj] & NEIGHMASK) + 1);
				}
		}
	}

	// the intact bonds of every owned atom from the pair's neighbour list and history
	void gather()
	{
		PairGran* pg = static_cast<PairGran*>(force->pair);
		NeighList* list = pg->list;
		NeighList* hl   = pg->listgranhistory;
		const int nlocal = atom->nlocal;
		sites_.resize(nlocal);
		for (int i = 0; i < nlocal; ++i) sites_[i].clear();
		if (!list || !hl) return;
		const int  dnum = pg->dnum();
		const int* tag  = atom->tag;
		namespace cbh   = crystal_bond::history;
		for (int ii = 0; ii < list->inum; ++ii) {
			const int     i    = list->ilist[ii];
			const int*    jl   = list->firstneigh[i];
			const double* hall = hl->firstdouble[i];
			if (!hall) continue;
			for (int jj = 0; jj < list->numneigh[i]; ++jj) {
				const double* h = hall + static_cast<size_t>(jj) * dnum + histOffset_;
				if (h[0] != 1.0) continue; // kBonded (cohesion_model_aniso_bond.h)
				const int          j = jl[jj] & NEIGHMASK;
				crystal_bond::Vec3 armA, armB;
				cbh::detail::get(h + 2 + cbh::offset::armA, armA);
				cbh::detail::get(h + 2 + cbh::offset::armB, armB);
				const crystal_bond::Vec3 lab = armA - armB; // x_b - x_a at formation, a = lower tag
				const crystal_bond::Vec3 lij = tag[i] < tag[j] ? lab : crystal_bond::Vec3(-lab);
				if (i < nlocal) sites_[i].push_back({ tag[j], j, lij });
				if (j < nlocal) sites_[j].push_back({ tag[i], i, -lij });
			}
		}
		for (int i = 0; i < nlocal; ++i)
			std::sort(sites_[i].begin(), sites_[i].end(), [](const Entry& a, const Entry& b) { return a.tag < b.tag; });
	}
};

} // namespace LAMMPS_NS

#endif // LMP_FIX_ANISO_BOND_VOLUMETRIC_H
#endif
