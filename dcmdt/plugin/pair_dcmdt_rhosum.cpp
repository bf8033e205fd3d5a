/* dcmdt: the summation density of sph/rhosum (3d) on a HALF neighbour list, as a
   LAMMPS plugin pair style (docs/engine.md 6, 6a).

   pair_style dcmdt/rhosum NSTEP [KERNEL]     KERNEL: quartic (the default) | wendland
   pair_style dcmdt/rhosum 1 continuity
   pair_coeff I J h [SCALE]

   SCALE (1 when left out) multiplies the pair's masses in the sum: the walls' share of the
   fluid's kernel where they fill it (numerics wall_fill_reach_over_spacing, docs/engine.md 7,
   "A wall that fills the kernel").
   rho_i = m_i W(0, h_ii) + sum_j m_j W(r_ij, h_ij), every NSTEP steps, with
     quartic   W(r, h) = 2.1541870227 (1 - r^2/h^2)^4 / h^3 (the kernel and the arithmetic of
               sph/rhosum in 3d), or
     wendland  W(r, h) = 21/(2 pi h^3) (1 - q)^4 (1 + 4q), q = r/h (Wendland's C2 function,
               positive definite in 3D; with dcmdt/sph's `wendland` gradient, docs/engine.md 7).
   The stock style asks for a full list, so it visits every pair twice, and LAMMPS builds that
   full list beside the half list the twin's other pair styles share. Here each pair is visited
   once and both sums are updated;
   the ghosts' shares are summed onto their owners by reverse communication, then rho is sent
   forward to the ghosts as by the stock style. The sums run in another order, so densities
   differ from the stock style's in their last bits (within 1e-15 relative,
   tests/test_plugin.py), and with them every chaotic trajectory. A type without a pair_coeff
   I I (the walls) has no self term: its rho is its fluid neighbours' share only (no force of
   the twin uses a wall's rho, and the twin reports the fluid's only).

   `continuity` (docs/engine.md 2): no summation; the continuity equation, integrated with the
   drift, rho_i(n+1) = rho_i(n) + dt sum_j m_j (v_i - v_j) . grad W(r_ij), h the pair_coeff's
   (the momentum's support; Lucy's gradient, that of dcmdt/sph lucy), evaluated at the force
   evaluation of step n+1: positions x(n+1), velocities v(n+1/2), the ones fix sph drifted the
   positions with. So the pressure at x(n+1) is that of rho(n+1), as a summation density's is.
   Fix sph's own kicks (rho(n+1/2) = rho(n) + dt/2 drho(x(n), vest(n)) before the pressure,
   the other half after it; dcmdt/sph ... nodrho leaves them nothing to add) give the pressure a
   density half a step behind the positions, and with vest an acoustic mode of frequency w
   grows at w^2 dt / 4 in the energy's rate (a linear oscillator's analysis,
   benchmarks/continuity_step.py), which only a viscous damping above that rate holds: the
   instability measured in 2 (finding 1), c0^2 dt <~ 12 nu. The update with the drift is the
   leapfrog of the pair (x, rho): the oscillator is neutral, and the viscosity damps it. No
   update at a run's set-up (only at a step), so a restart or a second run command does not
   move the density. Walls (no pair_coeff I I) keep their rho; their velocity and SPH mass
   enter the fluid's rate. */

#include "dcmdt_pair.h"

#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <cstring>
#include <vector>

using namespace LAMMPS_NS;

namespace {

class PairDcmdtRhosum : public dcmdt::PairBase {
 public:
  explicit PairDcmdtRhosum(LAMMPS *lmp) : PairBase(lmp)
  {
    comm_forward = 1; comm_reverse = 1;
    pair_table(&cut); pair_table(&ih); pair_table(&ihsq); pair_table(&mscale);
    type_table(&self);
  }
  ~PairDcmdtRhosum() override { release(); }
  void compute(int eflag, int vflag) override
  {
    ev_init(eflag, vflag);
    double **x = atom->x;
    double *rho = atom->rho;
    const int *type = atom->type;
    const double *mass = atom->mass;
    const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
    const int newton_pair = force->newton_pair;
    const int inum = list->inum;
    const int *ilist = list->ilist;
    if (continuity) {
      continuity_step(x, rho, type, mass, nlocal, nall, newton_pair, inum, ilist);
    } else if (nstep != 0 && (update->ntimestep % nstep) == 0) {
      for (int ii = 0; ii < inum; ii++) {
        const int i = ilist[ii];
        rho[i] = mass[type[i]] * self[type[i]];
      }
      if (newton_pair) for (int i = nlocal; i < nall; i++) rho[i] = 0.0;
      for (int ii = 0; ii < inum; ii++) {
        const int i = ilist[ii];
        const double xi = x[i][0], yi = x[i][1], zi = x[i][2];
        const int itype = type[i];
        const double mi = mass[itype];
        const double *cutsq_i = cutsq[itype];
        const double *ih_i = ih[itype];
        const double *ihsq_i = ihsq[itype];
        const double *mscale_i = mscale[itype];
        const int *jlist = list->firstneigh[i];
        const int jnum = list->numneigh[i];
        double rho_i = 0.0;
        for (int jj = 0; jj < jnum; jj++) {
          const int j = jlist[jj] & NEIGHMASK;
          const int jtype = type[j];
          const double dx = xi - x[j][0];
          const double dy = yi - x[j][1];
          const double dz = zi - x[j][2];
          const double rsq = dx * dx + dy * dy + dz * dz;
          if (rsq < cutsq_i[jtype]) {
            double wf;
            if (wendland) {
              const double q = sqrt(rsq) * ih_i[jtype];
              const double u = 1.0 - q;
              wf = 3.3422538049298023e0 * (u * u) * (u * u) * (1.0 + 4.0 * q)
                   * ihsq_i[jtype] * ih_i[jtype];
            } else {
              wf = 1.0 - rsq * ihsq_i[jtype];
              wf = wf * wf;
              wf = wf * wf;
              wf = 2.1541870227086614782e0 * wf * ihsq_i[jtype] * ih_i[jtype];
            }
            rho_i += mass[jtype] * mscale_i[jtype] * wf;
            if (newton_pair || j < nlocal) rho[j] += mi * mscale_i[jtype] * wf;
          }
        }
        rho[i] += rho_i;
      }
      if (newton_pair) comm->reverse_comm(this);
    }
    comm->forward_comm(this);
  }
  void settings(int narg, char **arg) override
  {
    continuity = narg == 2 && strcmp(arg[1], "continuity") == 0;
    if (narg < 1 || narg > 2 || (narg == 2 && !continuity && strcmp(arg[1], "quartic") != 0
                                 && strcmp(arg[1], "wendland") != 0))
      error->all(FLERR, "pair_style dcmdt/rhosum NSTEP [quartic|wendland|continuity]");
    nstep = utils::inumeric(FLERR, arg[0], false, lmp);
    wendland = narg == 2 && strcmp(arg[1], "wendland") == 0;
  }
  void coeff(int narg, char **arg) override
  {
    // SCALE (optional, 1 when left out): the pair's masses count SCALE times in the sum
    if (narg != 3 && narg != 4) error->all(FLERR, "pair_coeff I J h [SCALE] for dcmdt/rhosum");
    if (!allocated) allocate();
    int ilo, ihi, jlo, jhi;
    utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
    utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
    const double c = utils::numeric(FLERR, arg[2], false, lmp);
    const double sc = narg == 4 ? utils::numeric(FLERR, arg[3], false, lmp) : 1.0;
    if (sc < 0.0) error->all(FLERR, "pair_coeff for dcmdt/rhosum: SCALE must be >= 0");
    for (int i = ilo; i <= ihi; i++)
      for (int j = (jlo > i ? jlo : i); j <= jhi; j++) {
        cut[i][j] = c; mscale[i][j] = sc; setflag[i][j] = 1;
      }
  }
  void init_style() override
  {
    if (domain->dimension != 3) error->all(FLERR, "pair dcmdt/rhosum is written for 3d only");
    neighbor->add_request(this);    // the default request: a half list
  }
  double init_one(int i, int j) override
  {
    if (setflag[i][j] == 0) error->all(FLERR, "pair_coeff for dcmdt/rhosum not set");
    cut[j][i] = cut[i][j];
    mscale[j][i] = mscale[i][j];
    const double h = cut[i][j];
    ih[i][j] = ih[j][i] = 1.0 / h;
    ihsq[i][j] = ihsq[j][i] = ih[i][j] * ih[i][j];
    if (i == j) self[i] = (wendland ? 3.3422538049298023 : 2.1541870227086614782) / (h * h * h);
    return cut[i][j];
  }
  // continuity: rho_i(n+1) = rho_i(n) + dt sum_j m_j (v_i - v_j) . grad W_ij, the velocities the
  // half-kicked v(n+1/2) of the force evaluation at x(n+1), Lucy's gradient of support h: the
  // density is updated with the drift, as the positions are, so the pressure at x(n+1) is that
  // of rho(n+1) (fix sph's kicks use rho(n+1/2) and vest, which grows acoustic modes at
  // omega^2 dt / 4)
  void continuity_step(double **x, double *rho, const int *type, const double *mass, int nlocal,
                       int nall, int newton_pair, int inum, const int *ilist)
  {
    double **v = atom->v;
    rate.assign(nall, 0.0);
    for (int ii = 0; ii < inum; ii++) {
      const int i = ilist[ii];
      const int itype = type[i];
      const double mi = mass[itype];
      const int *jlist = list->firstneigh[i];
      const int jnum = list->numneigh[i];
      for (int jj = 0; jj < jnum; jj++) {
        const int j = jlist[jj] & NEIGHMASK;
        const int jtype = type[j];
        const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
        const double rsq = dx * dx + dy * dy + dz * dz;
        if (rsq < cutsq[itype][jtype]) {
          const double wfd = dcmdt::lucy_wfd(rsq, cut[itype][jtype], ih[itype][jtype],
                                             ihsq[itype][jtype]);
          const double dvdr = dx * (v[i][0] - v[j][0]) + dy * (v[i][1] - v[j][1])
                              + dz * (v[i][2] - v[j][2]);
          rate[i] += mass[jtype] * dvdr * wfd;
          if (newton_pair || j < nlocal) rate[j] += mi * dvdr * wfd;
        }
      }
    }
    phase = 1;
    if (newton_pair) comm->reverse_comm(this);
    phase = 0;
    if (!update->setupflag) {
      const double dt = update->dt;
      for (int ii = 0; ii < inum; ii++) {
        const int i = ilist[ii];
        if (self[type[i]] != 0.0) rho[i] += dt * rate[i];
      }
    }
  }
  int pack_forward_comm(int n, int *list_, double *buf, int, int *) override
  {
    const double *rho = atom->rho;
    for (int i = 0; i < n; i++) buf[i] = rho[list_[i]];
    return n;
  }
  void unpack_forward_comm(int n, int first_, double *buf) override
  {
    double *rho = atom->rho;
    for (int i = 0; i < n; i++) rho[first_ + i] = buf[i];
  }
  int pack_reverse_comm(int n, int first_, double *buf) override
  {
    const double *rho = phase ? rate.data() : atom->rho;
    for (int i = 0; i < n; i++) buf[i] = rho[first_ + i];
    return n;
  }
  void unpack_reverse_comm(int n, int *list_, double *buf) override
  {
    double *rho = phase ? rate.data() : atom->rho;
    for (int i = 0; i < n; i++) rho[list_[i]] += buf[i];
  }
 private:
  int nstep = 1;
  int wendland = 0, continuity = 0, phase = 0;
  std::vector<double> rate;
  double **cut = nullptr, **ih = nullptr, **ihsq = nullptr, **mscale = nullptr;
  double *self = nullptr;
};

}    // namespace

Pair *dcmdt_create_rhosum(LAMMPS *lmp)
{
  return new PairDcmdtRhosum(lmp);
}
