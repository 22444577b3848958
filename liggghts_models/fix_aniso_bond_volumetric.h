/* fix aniso_bond/volumetric -- the many-body volumetric term of crystal_bond/volumetric.hpp
   (issue 11, item 1) for the aniso_bond cohesion model. Header-only; part of crystal-dem,
   not of LIGGGHTS.

   Why: pairwise bonds cannot give nickel's positive Cauchy pressure (C12 > C44); the term
   E_i = 1/2 lambdaV V_i (ln J_i)^2 (J_i from the least-squares deformation gradient of
   particle i's bond vectors) adds lambdaV sum(V_i)/V to C11 and C12 and nothing to C44
   (docs/theory.md). The same term as YADE's AnisoBondVolumetric: this fix only gathers the
   bond vectors, calls crystal_bond::prepareVolumetricSite / evaluateVolumetricSite /
   updateVolumetricReference / volumetricSwapEnergy and scatters the forces. No physics here.

   Syntax (after pair_style gran ... cohesion aniso_bond):
     fix ID all aniso_bond/volumetric lambdaV <Pa> [volume_factor f]
       lambdaV        >= 0, the bulk-like modulus of the term [Pa]
       volume_factor  V_i = f 4/3 pi r_i^3 (default 1; the RVE uses 1 / solid fraction so
                      that sum V_i = box volume)
     f_ID     the term's energy [J] (LIGGGHTS' compute pe does not add it)
     f_ID[1]  the same; f_ID[2] the energy booked as reformDissip by the sites' changes of
              neighbours in this process's runs since the fix was defined [J]; f_ID[3] the number
              of such site changes; f_ID[4] the number of sites

   How (LIGGGHTS side):
   * Sites keep their own references (issue 8, docs/theory.md "Re-forming with the volumetric
     term"), as YADE's AnisoBondVolumetric: each owned atom carries, in a per-atom record that
     migrates with it (grow/copy/pack_exchange/unpack_exchange) and is written to restart files,
     its neighbours' keys (partner tag, periodic shift of the partner relative to the site) and
     the reference vector l0 of each. The first time the fix sees bonds the references are the
     bonds' formation arms (l0 = x_b - x_a at formation = armA - armB, a = lower tag); from then
     on crystal_bond::updateVolumetricReference decides: a re-formed bond keeps its pair, so the
     site is kept as it is (the one never re-based); a change of the neighbour set (a bond broken,
     released by the new-neighbour rule or formed between new neighbours) re-bases the site so
     that F and the energy are continuous, and the energy the change moves
     (crystal_bond::volumetricSwapEnergy) is booked as reformDissip: into compute
     aniso_bond/energy's element 9 when that compute exists, and into f_ID[2]. The vectors' change
     since the previous evaluation that the booking needs is dt (v_j - v_i) (velocity Verlet: the
     half-step velocities moved the positions); a deforming box's share is not included.
   * Periodic shift: s = I_i - I_j with I_k the image of atom k (owned: its image flags; ghosts:
     the owner's, less the shift of each communication that made the ghost, forward-communicated
     after each neighbour-list build), so that x_j - x_i = X_j - X_i + h s with X the unwrapped
     positions: YADE's cellDist. It does not change when atoms are wrapped into the box.
   * Bonds: the intact bonds (history flag 1) of each owned atom are read from the pair's
     neighbour list and contact history again after every neighbour-list rebuild, at the setup of
     a run, and whenever the intact bonds in the list change (a count and a hash of the bonded
     tag pairs, read every step); otherwise the sites, their A^-1 l0_j and partner indices are
     kept. With newton off every processor lists every bond of its own atoms, including those to
     ghosts. Entries are sorted by (partner tag, shift), so a site is the same numbers under any
     processor layout.
   * Forces on ghost neighbours go to a per-atom buffer that is reverse-communicated to the
     owners (also for periodic images under -np 1), then added to f.
   * Virial: sum over sites of l_j (x) f_j (= sum_k x_k f_k for the site's forces), tallied by
     the site's owner; compute pressure (with 'virial' or 'fix') includes it.
   * Time-step bound: the aniso_bond model calls addFrequencyBound() in each of its bound
     passes (setup of a run, formation, new neighbours), before it reduces the Gershgorin rows:
     the term's rows (crystal_bond::accumulateVolumetricFrequencyBound, neighbours' rows
     reverse-communicated) of the sites the current bonds lead to (not committed) are added per
     atom to the bonds' rows, as YADE's AnisoBondGuard does.
   * Refused: no aniso_bond pair style, lambdaV < 0 or not finite, volume_factor <= 0, an
     inverted site (det F <= 0), a former neighbour no longer in the neighbour list at a site's
     change (cannot happen with the model's contact_distance_factor check). */

#ifdef FIX_CLASS

FixStyle(aniso_bond/volumetric,FixAnisoBondVolumetric)

#else

#ifndef LMP_FIX_ANISO_BOND_VOLUMETRIC_H
#define LMP_FIX_ANISO_BOND_VOLUMETRIC_H

#include <crystal_bond/state.hpp>
#include <crystal_bond/volumetric.hpp>

#include "atom.h"
#include "comm.h"
#include "compute_aniso_bond_energy.h"
#include "domain.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "lmptype.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"
#include "pair_gran.h"

#include <mpi.h>
#include <algorithm>
#include <cmath>
#include <cstdint>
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
		scalar_flag     = 1; // the term's energy [J]
		vector_flag     = 1; // energy, booked swap energy, site changes, sites
		size_vector     = 4;
		global_freq     = 1;
		extscalar       = 1;
		extvector       = 1;
		virial_flag     = 1;
		comm_reverse    = 3;
		comm_forward    = 3; // image offsets of ghosts
		restart_global  = 1; // whether the references exist
		restart_peratom = 1; // the sites' references
		grow_arrays(atom->nmax);
		atom->add_callback(0);
		atom->add_callback(1);
	}

	~FixAnisoBondVolumetric()
	{
		atom->delete_callback(id, 0);
		atom->delete_callback(id, 1);
	}

	int setmask() { return FixConst::POST_FORCE; }

	// the aniso_bond model (cohesion_model_aniso_bond.h, connectToProperties) attaches with its
	// contact-history offset at every init; a run without it is refused
	void attach(int histOffset) { histOffset_ = histOffset; attached_ = true; }

	void init()
	{
		if (!attached_ || !dynamic_cast<PairGran*>(force->pair))
			error->all(FLERR, "fix aniso_bond/volumetric needs pair_style gran ... cohesion aniso_bond (the bonds are its contact history)");
		energyC_ = static_cast<ComputeAnisoBondEnergy*>(modify->find_compute_style_strict("aniso_bond/energy", 0));
	}

	void setup(int vflag) { post_force(vflag); }

	void post_force(int vflag)
	{
		if (vflag) v_setup(vflag);
		else evflag = 0;
		ensureImages();
		if (!referencesBuilt_) { // collective: every processor takes the first references at the same step
			build(true, cache_);
			int mine = anyBond_ ? 1 : 0, all = 0;
			MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_MAX, world);
			referencesBuilt_ = all != 0;
		} else refresh();
		const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
		buf_.assign(3 * static_cast<size_t>(nall), 0.0);
		double** x = atom->x;
		double   e = 0, w[6] = { 0, 0, 0, 0, 0, 0 };
		for (const Site& st : cache_) {
			const int i = st.i;
			l_.resize(st.j.size());
			for (size_t k = 0; k < st.j.size(); ++k) l_[k] = vec(x[st.j[k]]) - vec(x[i]);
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
			for (size_t k = 0; k < st.j.size(); ++k) {
				double* b = &buf_[3 * static_cast<size_t>(st.j[k])];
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

	double compute_vector(int n)
	{
		if (n == 0) return compute_scalar();
		double mine = n == 1 ? swapLocal_ : n == 2 ? static_cast<double>(changesLocal_) : static_cast<double>(cache_.size()), all = 0;
		MPI_Allreduce(&mine, &all, 1, MPI_DOUBLE, MPI_SUM, world);
		return all;
	}

	// Gershgorin rows of the term added to the translational rows (index 2 k) of the local
	// atoms, for the sites the current bonds lead to (not committed: the change and its energy
	// are made at the next post_force, where the forces switch). Collective (every processor's
	// pair calls it in the same pass).
	void addFrequencyBound(std::vector<double>& rows)
	{
		ensureImages();
		build(false, scratch_);
		const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
		buf_.assign(3 * static_cast<size_t>(nall), 0.0);
		std::vector<double>  ismNb;
		std::vector<double*> rowNb;
		for (const Site& st : scratch_) {
			ismNb.clear();
			rowNb.clear();
			for (const int j : st.j) {
				ismNb.push_back(ism(j));
				rowNb.push_back(&buf_[3 * static_cast<size_t>(j)]);
			}
			crystal_bond::accumulateVolumetricFrequencyBound(st.g, st.coeff, ism(st.i), ismNb, buf_[3 * static_cast<size_t>(st.i)], rowNb);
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

	// forward communication of the image offsets I (ensureImages): a ghost made with the shift
	// pbc of this swap sits at x_sender + h pbc, so its I is the sender's less pbc
	int pack_comm(int n, int* list, double* buf, int pbc_flag, int* pbc)
	{
		for (int k = 0; k < n; ++k)
			for (int c = 0; c < 3; ++c) buf[3 * k + c] = img_[3 * static_cast<size_t>(list[k]) + c] - (pbc_flag ? pbc[c] : 0);
		return 3;
	}

	void unpack_comm(int n, int first, double* buf)
	{
		for (int k = 0; k < n; ++k)
			for (int c = 0; c < 3; ++c) img_[3 * static_cast<size_t>(first + k) + c] = static_cast<int>(buf[3 * k + c]);
	}

	// --- per-atom site records: [tag, shift x y z, l0 x y z] per neighbour, sorted by key ---
	void grow_arrays(int nmax)
	{
		if (static_cast<int>(recs_.size()) < nmax) recs_.resize(nmax);
	}
	void copy_arrays(int i, int j, int) { recs_[j] = recs_[i]; }
	void set_arrays(int i) { recs_[i].clear(); }
	int  pack_exchange(int i, double* buf)
	{
		const std::vector<double>& r = recs_[i];
		buf[0] = static_cast<double>(r.size());
		std::copy(r.begin(), r.end(), buf + 1);
		return 1 + static_cast<int>(r.size());
	}
	int unpack_exchange(int nlocal, double* buf)
	{
		const int n = static_cast<int>(buf[0]);
		grow_arrays(nlocal + 1);
		recs_[nlocal].assign(buf + 1, buf + 1 + n);
		reserveExchange(recs_[nlocal].size());
		return 1 + n;
	}
	int pack_restart(int i, double* buf)
	{
		const std::vector<double>& r = recs_[i];
		buf[0] = static_cast<double>(r.size() + 1);
		std::copy(r.begin(), r.end(), buf + 1);
		return 1 + static_cast<int>(r.size());
	}
	void unpack_restart(int nlocal, int nth)
	{
		double** extra = atom->extra;
		int      m     = 0;
		for (int k = 0; k < nth; ++k) m += static_cast<int>(extra[nlocal][m]);
		const int n = static_cast<int>(extra[nlocal][m]) - 1;
		grow_arrays(nlocal + 1);
		recs_[nlocal].assign(extra[nlocal] + m + 1, extra[nlocal] + m + 1 + n);
		reserveExchange(recs_[nlocal].size());
	}
	int size_restart(int i) { return 1 + static_cast<int>(recs_[i].size()); }
	int maxsize_restart()
	{
		int mine = 1, all = 1;
		for (int i = 0; i < atom->nlocal; ++i) mine = std::max(mine, 1 + static_cast<int>(recs_[i].size()));
		MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_MAX, world);
		return all;
	}
	void write_restart(FILE* fp)
	{
		if (comm->me != 0) return;
		const double v    = referencesBuilt_ ? 1.0 : 0.0;
		const int    size = sizeof(double);
		fwrite(&size, sizeof(int), 1, fp);
		fwrite(&v, sizeof(double), 1, fp);
	}
	void restart(char* buf) { referencesBuilt_ = reinterpret_cast<double*>(buf)[0] != 0; }

	double memory_usage()
	{
		double b = 0;
		for (const auto& r : recs_) b += r.capacity() * sizeof(double);
		return b;
	}

private:
	enum Mode { kForces, kRows };
	static constexpr int kRec = 7; // values per neighbour in a site record
	// a bond or other neighbour-list entry of an owned atom, as the site sees it
	struct Entry {
		crystal_bond::VolumetricKey key; // partner tag, shift of the partner relative to the site
		int                         j;   // partner's local index (owned or ghost image) in this pass
		bool                        bonded;
		crystal_bond::Vec3          arm; // x_j - x_i at the bond's formation (bonded entries)
	};
	struct Site {
		int                             i;
		double                          coeff;
		std::vector<crystal_bond::Vec3> g; // A^-1 l0_j
		std::vector<int>                j; // neighbours' local indices, in key order
	};
	double                          lambdaV_ = 0, volumeFactor_ = 1;
	int                             histOffset_ = 0;
	bool                            attached_   = false;
	Mode                            mode_       = kForces;
	double                          energyLocal_ = 0;
	ComputeAnisoBondEnergy*         energyC_     = nullptr;
	bool                            referencesBuilt_ = false; // the first references were taken (global; restart)
	bool                            anyBond_         = false; // this processor saw a bond in the last build
	double                          swapLocal_       = 0;     // booked by this processor's sites
	bigint                          changesLocal_    = 0;
	std::vector<std::vector<double>> recs_;                   // per owned atom (migrates, restart)
	std::vector<int>                img_;                     // image offsets I of owned + ghost atoms
	bigint                          imgBuilds_ = -1;          // neighbor->ncalls img_ was made for
	std::vector<std::vector<Entry>> entries_;                 // per owned atom, sorted by key
	std::vector<double>             buf_;
	std::vector<crystal_bond::Vec3> l_, f_;
	std::vector<Site>               cache_, scratch_;
	bigint                          cacheBuilds_ = -1;
	double                          cacheSig_[2] = { -1, -1 };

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

	// image offsets of owned atoms from their image flags, of ghosts by forward communication;
	// after every neighbour-list build (ghosts are made anew only then) and in every setup pass
	// (Verlet::setup resets neighbor->ncalls to 0 before its build, so a count alone can repeat
	// across runs). Collective: ncalls and setupflag are the same on every processor, and both
	// callers are called by all.
	void ensureImages()
	{
		if (!update->setupflag && imgBuilds_ == neighbor->ncalls) return;
		imgBuilds_       = neighbor->ncalls;
		const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
		img_.assign(3 * static_cast<size_t>(nall), 0);
		const imageint* image = atom->image;
		for (int i = 0; i < nlocal; ++i) {
			img_[3 * static_cast<size_t>(i)]     = static_cast<int>((image[i] & IMGMASK) - IMGMAX);
			img_[3 * static_cast<size_t>(i) + 1] = static_cast<int>((image[i] >> IMGBITS & IMGMASK) - IMGMAX);
			img_[3 * static_cast<size_t>(i) + 2] = static_cast<int>((image[i] >> IMG2BITS) - IMGMAX);
		}
		comm->forward_comm_fix(this);
	}

	// sites rebuilt only when the bonds seen may have changed: a neighbour-list rebuild (indices
	// change), the setup of a run, or a change of the intact bonds in the list (formation,
	// breakage, release, new neighbours: a count and a hash over the bonded tag pairs, read every
	// step). Otherwise the cached sites are exact: the references only change with the set.
	void refresh()
	{
		double sig[2] = { 0, 0 };
		signature(sig);
		if (!update->setupflag && cacheBuilds_ == neighbor->ncalls && sig[0] == cacheSig_[0] && sig[1] == cacheSig_[1]) return;
		cacheBuilds_ = neighbor->ncalls;
		cacheSig_[0] = sig[0];
		cacheSig_[1] = sig[1];
		build(true, cache_);
	}

	static uint64_t mix(uint64_t z) // splitmix64's finaliser
	{
		z += 0x9e3779b97f4a7c15ULL;
		z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
		z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
		return z ^ (z >> 31);
	}

	// count and hash (a wrapping sum over the bonds, order-free) of the intact bonds in the
	// neighbour list (local to this rank), by tags, so that a release and a new bond in one
	// step are seen
	void signature(double* sig)
	{
		PairGran*  pg   = static_cast<PairGran*>(force->pair);
		NeighList* list = pg->list;
		NeighList* hl   = pg->listgranhistory;
		if (!list || !hl) return;
		const int  dnum = pg->dnum();
		const int* tag  = atom->tag;
		uint64_t   h    = 0;
		for (int ii = 0; ii < list->inum; ++ii) {
			const int     i    = list->ilist[ii];
			const double* hall = hl->firstdouble[i];
			if (!hall) continue;
			for (int jj = 0; jj < list->numneigh[i]; ++jj)
				if (hall[static_cast<size_t>(jj) * dnum + histOffset_] == 1.0) {
					const int j = list->firstneigh[i][jj] & NEIGHMASK;
					sig[0] += 1;
					h += mix((static_cast<uint64_t>(std::min(tag[i], tag[j])) << 32) | static_cast<uint32_t>(std::max(tag[i], tag[j])));
				}
		}
		sig[1] = static_cast<double>(h >> 11); // 53 bits, exact in a double
	}

	// every neighbour-list entry of every owned atom (bonded or not), with its key, sorted by key
	void gather()
	{
		PairGran*  pg     = static_cast<PairGran*>(force->pair);
		NeighList* list   = pg->list;
		NeighList* hl     = pg->listgranhistory;
		const int  nlocal = atom->nlocal;
		entries_.resize(nlocal);
		for (int i = 0; i < nlocal; ++i) entries_[i].clear();
		anyBond_ = false;
		if (!list || !hl) return;
		if (img_.size() < 3 * static_cast<size_t>(nlocal + atom->nghost))
			error->one(FLERR, "fix aniso_bond/volumetric: internal error: image offsets older than the ghost atoms");
		const int  dnum = pg->dnum();
		const int* tag  = atom->tag;
		namespace cbh   = crystal_bond::history;
		auto key = [&](int site, int other) {
			crystal_bond::VolumetricKey k;
			k.id = tag[other];
			for (int c = 0; c < 3; ++c) k.shift[c] = img_[3 * static_cast<size_t>(site) + c] - img_[3 * static_cast<size_t>(other) + c];
			return k;
		};
		for (int ii = 0; ii < list->inum; ++ii) {
			const int     i    = list->ilist[ii];
			const int*    jl   = list->firstneigh[i];
			const double* hall = hl->firstdouble[i];
			if (!hall) continue;
			for (int jj = 0; jj < list->numneigh[i]; ++jj) {
				const double*      h      = hall + static_cast<size_t>(jj) * dnum + histOffset_;
				const int          j      = jl[jj] & NEIGHMASK;
				const bool         bonded = h[0] == 1.0; // kBonded (cohesion_model_aniso_bond.h)
				crystal_bond::Vec3 lij    = crystal_bond::Vec3::Zero();
				if (bonded) {
					anyBond_ = true;
					crystal_bond::Vec3 armA, armB;
					cbh::detail::get(h + 2 + cbh::offset::armA, armA);
					cbh::detail::get(h + 2 + cbh::offset::armB, armB);
					const crystal_bond::Vec3 lab = armA - armB; // x_b - x_a at formation, a = lower tag
					lij                          = tag[i] < tag[j] ? lab : crystal_bond::Vec3(-lab);
				}
				if (i < nlocal) entries_[i].push_back({ key(i, j), j, bonded, lij });
				if (j < nlocal) entries_[j].push_back({ key(j, i), i, bonded, crystal_bond::Vec3(-lij) });
			}
		}
		for (int i = 0; i < nlocal; ++i)
			std::sort(entries_[i].begin(), entries_[i].end(), [](const Entry& a, const Entry& b) { return a.key < b.key; });
	}

	static crystal_bond::VolumetricKey recKey(const double* r)
	{
		crystal_bond::VolumetricKey k;
		k.id = static_cast<long>(r[0]);
		for (int c = 0; c < 3; ++c) k.shift[c] = static_cast<int>(r[1 + c]);
		return k;
	}

	void failAtom(int i, const char* what)
	{
		char msg[600];
		snprintf(msg, sizeof(msg), "fix aniso_bond/volumetric, atom %d: %s", atom->tag[i], what);
		error->one(FLERR, msg);
	}

	// The sites of the current bonds into out. The first time: references from the formation
	// arms; then, per owned atom, crystal_bond::updateVolumetricReference from its record (YADE's
	// AnisoBondVolumetric::build). commit: the records are replaced, and the energy of the changes
	// is booked (a time step: with the vectors' change dt (v_j - v_i); a setup pass: nothing moved).
	void build(bool commit, std::vector<Site>& out)
	{
		namespace cb = crystal_bond;
		gather();
		out.clear();
		const int  nlocal = atom->nlocal;
		double**   x      = atom->x;
		double**   v      = atom->v;
		const bool moved  = !update->setupflag;
		const double dt   = update->dt;
		double     swap   = 0;
		bigint     changes = 0;
		size_t     maxRec = 0;
		std::vector<cb::VolumetricKey> oldKeys, newKeys;
		std::vector<cb::Vec3>          oldL0, newL0, lOld, lNew, dlOld, dlNew, gOld, arms;
		std::vector<int>               jOld, jNew;
		for (int i = 0; i < nlocal; ++i) {
			const std::vector<Entry>& en = entries_[i];
			newKeys.clear(), lNew.clear(), jNew.clear(), arms.clear(), dlNew.clear();
			for (const Entry& e : en)
				if (e.bonded) {
					if (!newKeys.empty() && newKeys.back() == e.key) failAtom(i, "two bonds to the same neighbour image (neighbour list)");
					newKeys.push_back(e.key);
					jNew.push_back(e.j);
					lNew.push_back(vec(x[e.j]) - vec(x[i]));
					arms.push_back(e.arm);
					if (moved) dlNew.push_back(dt * (vec(v[e.j]) - vec(v[i])));
				}
			Site s;
			s.i     = i;
			s.coeff = coeff(i);
			if (!referencesBuilt_) { // the first sites: references from the bonds' formation arms
				if (!cb::prepareVolumetricSite(arms, s.g)) {
					if (commit) recs_[i].clear();
					continue;
				}
				s.j = jNew;
				out.push_back(std::move(s));
				if (commit) store(i, newKeys, arms, maxRec);
				continue;
			}
			const std::vector<double>& rec = recs_[i];
			const size_t               n   = rec.size() / kRec;
			oldKeys.resize(n), oldL0.resize(n);
			for (size_t k = 0; k < n; ++k) {
				oldKeys[k] = recKey(&rec[kRec * k]);
				oldL0[k]   = cb::Vec3(rec[kRec * k + 4], rec[kRec * k + 5], rec[kRec * k + 6]);
			}
			if (n > 0 && oldKeys == newKeys) { // the same neighbours (re-formings keep the pairs): the site as it is
				if (!cb::prepareVolumetricSite(oldL0, s.g)) continue;
				s.j = jNew;
				out.push_back(std::move(s));
				maxRec = std::max(maxRec, rec.size());
				continue;
			}
			if (n == 0 && newKeys.size() < 3) continue; // no site before, none now
			// the former neighbours' current vectors, from their neighbour-list entries
			lOld.clear(), dlOld.clear(), jOld.clear();
			for (const cb::VolumetricKey& k : oldKeys) {
				const auto it = std::lower_bound(en.begin(), en.end(), k, [](const Entry& e, const cb::VolumetricKey& key) { return e.key < key; });
				if (it == en.end() || it->key != k) {
					char what[300];
					snprintf(what, sizeof(what), "its former neighbour %ld (shift %d %d %d) is not in the neighbour list at the change of its "
					         "neighbours (it moved beyond the neighbour cutoff within one step)", k.id, k.shift[0], k.shift[1], k.shift[2]);
					failAtom(i, what);
				}
				lOld.push_back(vec(x[it->j]) - vec(x[i]));
				if (moved) dlOld.push_back(dt * (vec(v[it->j]) - vec(v[i])));
			}
			cb::VolumetricSiteUpdate u = cb::VolumetricSiteUpdate::None;
			try {
				u = cb::updateVolumetricReference(oldKeys, oldL0, lOld, newKeys, lNew, newL0);
			} catch (const std::exception& ex) {
				failAtom(i, ex.what());
			}
			if (u == cb::VolumetricSiteUpdate::None) continue;
			const bool site = u != cb::VolumetricSiteUpdate::Ended;
			if (site) cb::prepareVolumetricSite(newL0, s.g);
			if (commit) {
				++changes;
				gOld.clear();
				if (n > 0) cb::prepareVolumetricSite(oldL0, gOld);
				try {
					swap += cb::volumetricSwapEnergy(s.coeff, gOld, lOld, dlOld, s.g, lNew, dlNew);
				} catch (const std::exception& ex) {
					failAtom(i, ex.what());
				}
				if (site) store(i, newKeys, newL0, maxRec);
				else recs_[i].clear();
			}
			if (!site) continue;
			s.j = jNew;
			out.push_back(std::move(s));
		}
		if (!commit) return;
		swapLocal_ += swap;
		changesLocal_ += changes;
		if (energyC_ && changes) energyC_->local[ComputeAnisoBondEnergy::Reform] += swap;
		reserveExchange(maxRec);
	}

	// room for the largest record in the per-atom exchange buffer (Comm::exchange reads
	// maxexchange_fix, which the other fixes raise to their own need): added to it, once
	int reserved_ = 0;
	void reserveExchange(size_t recSize)
	{
		const int need = 1 + static_cast<int>(recSize);
		if (need <= reserved_) return;
		comm->maxexchange_fix += need - reserved_;
		reserved_ = need;
	}

	void store(int i, const std::vector<crystal_bond::VolumetricKey>& keys, const std::vector<crystal_bond::Vec3>& l0, size_t& maxRec)
	{
		std::vector<double>& r = recs_[i];
		r.resize(kRec * keys.size());
		for (size_t k = 0; k < keys.size(); ++k) {
			double* p = &r[kRec * k];
			p[0]      = static_cast<double>(keys[k].id);
			for (int c = 0; c < 3; ++c) {
				p[1 + c] = keys[k].shift[c];
				p[4 + c] = l0[k][c];
			}
		}
		maxRec = std::max(maxRec, r.size());
	}
};

} // namespace LAMMPS_NS

#endif // LMP_FIX_ANISO_BOND_VOLUMETRIC_H
#endif
