/* dcmdt: the twin's no-slip wall drag as a LAMMPS plugin pair style (docs/engine.md 3, 6).

   pair_style dcmdt/drag CUTOFF
   pair_coeff I J GAMMA_PARALLEL GAMMA_PERPENDICULAR [CUTOFF]

   Force on i from j within the cutoff, with r = x_i - x_j, e = r/|r|, dv = v_i - v_j:
     F = -gamma_par (e . dv) e - gamma_perp (1 - e e) dv
   the dissipative part of a DPD interaction with a flat weight. The stock style the twin used
   for it, dpd/ext/tstat at zero temperature with weight exponents 0, evaluates the same
   expression and adds a random force of amplitude sqrt(2 kB T gamma) = 0, for which it draws
   four Gaussian numbers per pair, and it takes pow(w, 0) twice: 16-24 % of the twin's pair
   time (benchmarks/engine.py --cases pairs). Here the arithmetic is written in the order that
   style evaluates it, so that its forces, and with them the trajectories, are the same to the
   last bit (tests/test_plugin.py compares whole runs byte for byte). Built into the twin's
   plugin (dcmdt_plugin.cpp) by dcmdt.lammps_plugin; compiled without contraction of
   multiply-adds for that reason. */

#include "dcmdt_pair.h"

#include "comm.h"
#include "error.h"
#include "force.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "utils.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

namespace {

constexpr double TINY_DISTANCE = 1.0e-10;    // coincident pair: no direction, no force

class PairDcmdtDrag : public dcmdt::PairBase {
 public:
  explicit PairDcmdtDrag(LAMMPS *lmp) : PairBase(lmp)
  {
    pair_table(&cut);
    pair_table(&gamma_par);
    pair_table(&gamma_perp);
  }
  ~PairDcmdtDrag() override { release(); }

  void compute(int eflag, int vflag) override
  {
    ev_init(eflag, vflag);
    double **x = atom->x;
    double **v = atom->v;
    double **f = atom->f;
    const int *type = atom->type;
    const int nlocal = atom->nlocal;
    const double *special = force->special_lj;
    const int newton_pair = force->newton_pair;

    for (int ii = 0; ii < list->inum; ii++) {
      const int i = list->ilist[ii];
      const double xi = x[i][0], yi = x[i][1], zi = x[i][2];
      const double vxi = v[i][0], vyi = v[i][1], vzi = v[i][2];
      const int itype = type[i];
      const int *jlist = list->firstneigh[i];
      const int jnum = list->numneigh[i];
      for (int jj = 0; jj < jnum; jj++) {
        int j = jlist[jj];
        const double factor = special[sbmask(j)];
        j &= NEIGHMASK;
        const double dx = xi - x[j][0];
        const double dy = yi - x[j][1];
        const double dz = zi - x[j][2];
        const double rsq = dx * dx + dy * dy + dz * dz;
        const int jtype = type[j];
        if (rsq >= cutsq[itype][jtype]) continue;
        const double r = sqrt(rsq);
        if (r < TINY_DISTANCE) continue;
        const double rinv = 1.0 / r;
        const double dvx = vxi - v[j][0];
        const double dvy = vyi - v[j][1];
        const double dvz = vzi - v[j][2];
        const double along = dx * dvx + dy * dvy + dz * dvz;
        // the projector across the pair axis, 1 - e e
        const double pxx = 1.0 - dx * dx * rinv * rinv;
        const double pxy = -dx * dy * rinv * rinv;
        const double pxz = -dx * dz * rinv * rinv;
        const double pyy = 1.0 - dy * dy * rinv * rinv;
        const double pyz = -dy * dz * rinv * rinv;
        const double pzz = 1.0 - dz * dz * rinv * rinv;
        const double fpair = -factor * gamma_par[itype][jtype] * along * rinv;
        double fx = fpair * rinv * dx;
        double fy = fpair * rinv * dy;
        double fz = fpair * rinv * dz;
        const double across = factor * gamma_perp[itype][jtype];
        fx -= across * (pxx * dvx + pxy * dvy + pxz * dvz);
        fy -= across * (pxy * dvx + pyy * dvy + pyz * dvz);
        fz -= across * (pxz * dvx + pyz * dvy + pzz * dvz);
        f[i][0] += fx;
        f[i][1] += fy;
        f[i][2] += fz;
        if (newton_pair || j < nlocal) {
          f[j][0] -= fx;
          f[j][1] -= fy;
          f[j][2] -= fz;
        }
        if (evflag) ev_tally_xyz(i, j, nlocal, newton_pair, 0.0, 0.0, fx, fy, fz, dx, dy, dz);
      }
    }
    if (vflag_fdotr) virial_fdotr_compute();
  }

  void settings(int narg, char **arg) override
  {
    if (narg != 1) error->all(FLERR, "pair_style dcmdt/drag takes one argument: the cutoff");
    cut_global = utils::numeric(FLERR, arg[0], false, lmp);
    if (cut_global <= 0.0) error->all(FLERR, "pair_style dcmdt/drag: the cutoff must be > 0");
  }

  void coeff(int narg, char **arg) override
  {
    if (narg < 4 || narg > 5)
      error->all(FLERR, "pair_coeff I J gamma_parallel gamma_perpendicular [cutoff] for dcmdt/drag");
    if (!allocated) allocate();
    int ilo, ihi, jlo, jhi;
    utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
    utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
    const double g_par = utils::numeric(FLERR, arg[2], false, lmp);
    const double g_perp = utils::numeric(FLERR, arg[3], false, lmp);
    const double c = narg == 5 ? utils::numeric(FLERR, arg[4], false, lmp) : cut_global;
    int count = 0;
    for (int i = ilo; i <= ihi; i++)
      for (int j = (jlo > i ? jlo : i); j <= jhi; j++) {
        gamma_par[i][j] = g_par;
        gamma_perp[i][j] = g_perp;
        cut[i][j] = c;
        setflag[i][j] = 1;
        count++;
      }
    if (count == 0) error->all(FLERR, "pair_coeff for dcmdt/drag set no type pair");
  }

  void init_style() override
  {
    if (!comm->ghost_velocity)
      error->all(FLERR, "pair_style dcmdt/drag needs ghost velocities: comm_modify vel yes");
    neighbor->add_request(this);
  }

  double init_one(int i, int j) override
  {
    if (setflag[i][j] == 0) error->all(FLERR, "pair_coeff for dcmdt/drag not set for all type pairs");
    gamma_par[j][i] = gamma_par[i][j];
    gamma_perp[j][i] = gamma_perp[i][j];
    cut[j][i] = cut[i][j];
    return cut[i][j];
  }

 private:
  double cut_global = 0.0;
  double **cut = nullptr;
  double **gamma_par = nullptr;
  double **gamma_perp = nullptr;
};

}    // namespace

Pair *dcmdt_create_drag(LAMMPS *lmp)
{
  return new PairDcmdtDrag(lmp);
}
