/* dcmdt: the summation density of sph/rhosum (3d) on a HALF neighbour list, as a
   LAMMPS plugin pair style (docs/engine.md 6, 6a).

   pair_style dcmdt/rhosum NSTEP [KERNEL]     KERNEL: quartic (the default) | wendland
   pair_coeff I J h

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
   the twin uses a wall's rho, and the twin reports the fluid's only). */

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

using namespace LAMMPS_NS;

namespace {

class PairDcmdtRhosum : public dcmdt::PairBase {
 public:
  explicit PairDcmdtRhosum(LAMMPS *lmp) : PairBase(lmp)
  {
    comm_forward = 1; comm_reverse = 1;
    pair_table(&cut); pair_table(&ih); pair_table(&ihsq); type_table(&self);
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
    if (nstep != 0 && (update->ntimestep % nstep) == 0) {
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
            rho_i += mass[jtype] * wf;
            if (newton_pair || j < nlocal) rho[j] += mi * wf;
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
    if (narg < 1 || narg > 2 || (narg == 2 && strcmp(arg[1], "quartic") != 0
                                 && strcmp(arg[1], "wendland") != 0))
      error->all(FLERR, "pair_style dcmdt/rhosum NSTEP [quartic|wendland]");
    nstep = utils::inumeric(FLERR, arg[0], false, lmp);
    wendland = narg == 2 && strcmp(arg[1], "wendland") == 0;
  }
  void coeff(int narg, char **arg) override
  {
    if (narg != 3) error->all(FLERR, "pair_coeff I J h for dcmdt/rhosum");
    if (!allocated) allocate();
    int ilo, ihi, jlo, jhi;
    utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
    utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
    const double c = utils::numeric(FLERR, arg[2], false, lmp);
    for (int i = ilo; i <= ihi; i++)
      for (int j = (jlo > i ? jlo : i); j <= jhi; j++) { cut[i][j] = c; setflag[i][j] = 1; }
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
    const double h = cut[i][j];
    ih[i][j] = ih[j][i] = 1.0 / h;
    ihsq[i][j] = ihsq[j][i] = ih[i][j] * ih[i][j];
    if (i == j) self[i] = (wendland ? 3.3422538049298023 : 2.1541870227086614782) / (h * h * h);
    return cut[i][j];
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
    const double *rho = atom->rho;
    for (int i = 0; i < n; i++) buf[i] = rho[first_ + i];
    return n;
  }
  void unpack_reverse_comm(int n, int *list_, double *buf) override
  {
    double *rho = atom->rho;
    for (int i = 0; i < n; i++) rho[list_[i]] += buf[i];
  }
 private:
  int nstep = 1;
  int wendland = 0;
  double **cut = nullptr, **ih = nullptr, **ihsq = nullptr;
  double *self = nullptr;
};

}    // namespace

Pair *dcmdt_create_rhosum(LAMMPS *lmp)
{
  return new PairDcmdtRhosum(lmp);
}
