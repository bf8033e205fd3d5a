/* dcmdt: the fluid momentum of sph/taitwater/morris (3d) with a choice of kernel, as a LAMMPS
   plugin pair style (docs/engine.md 7).

   pair_style dcmdt/sph KERNEL [hydro GX GY GZ C [surface ... [traction ...]] [uniform]] [nodrho]
   KERNEL: lucy | wendland
   pair_coeff I J rho0 c0 eta_Morris h
   pair_coeff I J rho0 c0 0 h SCALE              (a fluid-wall pair of a wall filling the kernel)

   With SCALE the pair is a fluid-wall pair of the walls that fill the fluid's summation kernel
   (numerics wall_fill_reach_over_spacing, docs/engine.md 7, "A wall that fills the kernel"):
   the wall's mass counts SCALE times, as in dcmdt/rhosum's pair of the same support, and a
   wall has no pressure, so the pair's force is -m_i m_w SCALE (p_i/rho_i^2) grad W, the
   fluid's own pressure term, which the density's wall share gives a fluid particle as its
   one-sided neighbours do, pushed back by the wall; its reaction loads the wall. No viscous
   part (the no-slip is the drag's), and the line leaves rho0 and c0 of I and J as they are.

   Tait pressure p = B ((rho/rho0)^7 - 1), B = c0^2 rho0 / 7; pressure force
   -m_i m_j (p_i/rho_i^2 + p_j/rho_j^2) grad W; Morris viscosity 2 eta m_i m_j / (rho_i rho_j)
   (dW/dr / r) dv; the density rate and thermal-energy rate as the stock style writes them.
   With `lucy` the kernel, the arithmetic and its order are those of the stock
   sph/taitwater/morris, so its forces are the stock style's to the last bit
   (tests/test_plugin.py). With `wendland` the gradient is that of Wendland's C2 function of
   support h, W = 21/(2 pi h^3) (1 - q)^4 (1 + 4q), q = r/h, whose 3D Fourier transform is
   positive: the pressure force then has no pairing instability, which Lucy's kernel (its
   transform negative at k h = 10.2) has in 3D (dcmdt.kernels). As in the stock style, wfd is
   dW/dr / r:
     Lucy      -105 * 12 / (16 pi) (h - r)^2 / h^7 = -25.0669... (h - r)^2 / h^7
     Wendland  -21 * 20 / (2 pi)   (h - r)^3 / h^8 = -66.8450... (h - r)^3 / h^8

   `hydro GX GY GZ C` (the hydrostatic subtraction, docs/engine.md 7): the pair forces take the
   pressure p - p_h, p_h = rho0 max(g . x + C, 0) the hydrostatic state of a fluid at rest below
   the level C / |g| (rho0 |g| depth below it, 0 at and above it), and each particle below the
   level gets the force of that state's gradient exactly, -m_i rho0 g / rho_i; with fix
   gravity's m_i g the sum is the continuum's -grad p / rho + g for any p. Above the level the
   style is the stock one: before 2026-12-22 p_h ran on, negative, above the level and every
   particle got the body force, so fluid lifted above the level was weightless (the pair
   forces cannot move a detached blob's centre of mass) and its free surface carried the
   pressure rho0 |g| height (docs/engine.md 7). The pair term stays antisymmetric
   (momentum is conserved; the exact term is a body force like gravity). What it changes: a
   uniform positive pressure acts on the particle arrangement as the pair potential
   2 m^2 p / rho^2 W (a shear modulus of the order of p); under gravity the twin's fluid carries
   0-300 Pa, about 1e3 x its viscous stresses, so at rest it holds a yield stress and a pipe of
   it, loaded by its own weight, barely flows (measured). Subtracting the hydrostatic part
   leaves the dynamic pressure, of the order of the flow's stresses. Without `hydro`, p_h = 0
   and the arithmetic is the stock style's (x - 0.0 is x).

   `traction STEP SOFT CELL LIFT FILE` (after `surface ...`; docs/engine.md 7, "The free
   surface's weight as a potential"): until step STEP the fixed level C. From STEP on every
   fluid particle up to LIFT above the level is weightless (p_h = rho0 (g . x + C), without the
   clip at the level, and the exact body force; the level stays C, so the settled fluid's pair
   pressure does not jump at STEP), a splash higher than that keeps its weight (its body force
   is not cancelled: the potential m |g| max(z - C / |g| - LIFT, 0)), and the free surface
   carries its weight as a potential of the particles,
     U = 1/2 sum_b K_b (eta_b - L_b)^2,   eta_b = Z_b + SOFT ln sum_i phi_b(x_i) exp((z_i - Z_b) / SOFT),
   eta_b the soft maximum (scale SOFT) of the fluid's heights in axial bin b (the `surface`
   bins of BIN, and its break; its LAYER and OFFSET are not used), phi_b the hat functions of the bin centres (a partition of unity along the axis; not
   across the break), Z_b the bin's highest height (for the arithmetic only: eta_b does not
   depend on it), L_b = eta_b at STEP, K_b = rho0 |g| x the bin's surface area at STEP (its
   columns of CELL x CELL across g that hold fluid). Each particle gets F = -grad_i U: a crest
   is pushed down and a trough pulled up with the weight of the fluid above or missing from
   the rest level, shared by the bin's top particles by their soft-maximum weights. U is a
   potential of the positions, so the traction does no net work over a cycle (the column-top
   tractions that preceded it pumped energy into the DCM's fluid, docs/engine.md 7). The rest
   state is written to FILE at STEP and read back from it by a run resumed after STEP, so a
   resumed run is the uninterrupted one.

   `uniform` (after `hydro ...`; docs/engine.md 7, "A fluid uniform at rest"): the pair forces
   take the Tait pressure p itself, the body force stays the exact -m_i rho0 g / rho_i below the
   level. The fluid's pressure is then p_h + p, its density carries only the pressure beyond
   the hydrostatic state, and at rest it is rho0 at every depth (without `uniform` p_h + (p -
   p_h): the density carries the whole pressure and is compressed by rho0 g depth / c0^2, 1-1.5 %
   at the DCM's bottom wall at c0 = 5 m/s). The pair pressure at rest is zero either way.

   `nodrho`: the style leaves atom->drho as it is (0 after LAMMPS clears it), so fix sph's
   density kicks add nothing: the density is then dcmdt/rhosum's `continuity` update, which
   takes the drift's velocity (pair_dcmdt_rhosum.cpp). */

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
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

using namespace LAMMPS_NS;

namespace {

class PairDcmdtSph : public dcmdt::PairBase {
 public:
  explicit PairDcmdtSph(LAMMPS *lmp) : PairBase(lmp)
  {
    if ((atom->esph_flag != 1) || (atom->rho_flag != 1) || (atom->vest_flag != 1))
      error->all(FLERR, "pair dcmdt/sph needs atom_style sph's energy, density and vest");
    pair_table(&cut); pair_table(&viscosity); pair_table(&mscale);
    type_table(&rho0); type_table(&B);
  }
  ~PairDcmdtSph() override { release(); }
  void compute(int eflag, int vflag) override
  {
    ev_init(eflag, vflag);
    double **v = atom->vest;
    double **x = atom->x;
    double **f = atom->f;
    const double *rho = atom->rho;
    const double *mass = atom->mass;
    double *desph = atom->desph;
    double *drho = atom->drho;
    const int *type = atom->type;
    const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
    const int newton_pair = force->newton_pair;
    const int inum = list->inum;
    const int *ilist = list->ilist;
    // gather what a pair reads of each particle into one cache line and what it writes into
    // another; the arithmetic and its order are unchanged, so the sums are the same to the bit
    pack(nall);
    if (surface) surface_levels(nlocal, x, rho, type);
    for (int k = 0; k < nall; k++) {
      In &a = in[k];
      a.x = x[k][0]; a.y = x[k][1]; a.z = x[k][2];
      a.vx = v[k][0]; a.vy = v[k][1]; a.vz = v[k][2];
      a.rho = rho[k];
      const int t = type[k];
      if (rho0[t] != 0.0) {
        const double tmp = rho[k] / rho0[t];
        const double p3 = tmp * tmp * tmp;
        const double ph = uniform ? 0.0 : hydro_p(t, x[k], rho[k]);
        a.p = (B[t] * (p3 * p3 * tmp - 1.0) - ph) / (rho[k] * rho[k]);
      } else {
        a.p = 0.0;
      }
      Out &o = out[k];
      o.fx = f[k][0]; o.fy = f[k][1]; o.fz = f[k][2]; o.drho = drho[k]; o.desph = desph[k];
    }
    for (int ii = 0; ii < inum; ii++) {
      const int i = ilist[ii];
      const In &ai = in[i];
      Out &oi = out[i];
      const double xtmp = ai.x, ytmp = ai.y, ztmp = ai.z;
      const double vxtmp = ai.vx, vytmp = ai.vy, vztmp = ai.vz;
      const double rhoi = ai.rho;
      const int itype = type[i];
      const int *jlist = list->firstneigh[i];
      const int jnum = list->numneigh[i];
      const double imass = mass[itype];
      const double fi = ai.p;
      if (frozen) {                        // traction: weightless, and the surface's potential
        if (fluid_like(itype, rhoi)) {
          if (x[i][2] < level / -g[2] + trac_lift) {   // a splash above the lift keeps its weight
            const double w = -imass * rho0[itype] / rhoi;
            oi.fx += w * g[0]; oi.fy += w * g[1]; oi.fz += w * g[2];
          }
          traction_force(x[i], oi);
        }
      } else if (hydro_p(itype, x[i], rhoi) > 0.0) {     // the hydrostatic state's gradient, exactly
        const double w = -imass * rho0[itype] / rhoi;
        if (surface && !traction) {          // with the level's slope along x
          double lv, slope;
          level_at(x[i][0], lv, slope);
          oi.fx += w * (g[0] + slope);
        } else {
          oi.fx += w * g[0];
        }
        oi.fy += w * g[1]; oi.fz += w * g[2];
      }
      const double *cutsq_i = cutsq[itype];
      const double *cut_i = cut[itype];
      const double *visc_i = viscosity[itype];
      const double *mscale_i = mscale[itype];
      for (int jj = 0; jj < jnum; jj++) {
        const int j = jlist[jj] & NEIGHMASK;
        const In &aj = in[j];
        const double delx = xtmp - aj.x;
        const double dely = ytmp - aj.y;
        const double delz = ztmp - aj.z;
        const double rsq = delx * delx + dely * dely + delz * delz;
        const int jtype = type[j];
        if (rsq < cutsq_i[jtype]) {
          const double jmass = mass[jtype] * mscale_i[jtype];
          const double h = cut_i[jtype];
          const double ih = 1.0 / h;
          const double ihsq = ih * ih;
          double wfd;
          if (wendland) {
            wfd = h - sqrt(rsq);
            wfd = -66.845076098596053812e0 * wfd * wfd * wfd * ihsq * ihsq * ihsq * ihsq;
          } else {
            wfd = dcmdt::lucy_wfd(rsq, h, ih, ihsq);
          }
          const double fj = aj.p;
          const double velx = vxtmp - aj.vx;
          const double vely = vytmp - aj.vy;
          const double velz = vztmp - aj.vz;
          const double delVdotDelR = delx * velx + dely * vely + delz * velz;
          double fvisc = 0.0;               // none on a wall pair (a wall's rho may be 0)
          if (visc_i[jtype] != 0.0) {
            fvisc = 2 * visc_i[jtype] / (rhoi * aj.rho);
            fvisc *= imass * jmass * wfd;
          }
          const double fpair = -imass * jmass * (fi + fj) * wfd;
          const double deltaE =
              -0.5 * (fpair * delVdotDelR + fvisc * (velx * velx + vely * vely + velz * velz));
          oi.fx += delx * fpair + velx * fvisc;
          oi.fy += dely * fpair + vely * fvisc;
          oi.fz += delz * fpair + velz * fvisc;
          oi.drho += jmass * delVdotDelR * wfd;
          oi.desph += deltaE;
          if (newton_pair || j < nlocal) {
            Out &oj = out[j];
            oj.fx -= delx * fpair + velx * fvisc;
            oj.fy -= dely * fpair + vely * fvisc;
            oj.fz -= delz * fpair + velz * fvisc;
            oj.desph += deltaE;
            oj.drho += imass * delVdotDelR * wfd;
          }
          if (evflag) ev_tally(i, j, nlocal, newton_pair, 0.0, 0.0, fpair, delx, dely, delz);
        }
      }
    }
    for (int k = 0; k < nall; k++) {
      const Out &o = out[k];
      f[k][0] = o.fx; f[k][1] = o.fy; f[k][2] = o.fz; desph[k] = o.desph;
      if (!nodrho) drho[k] = o.drho;
    }
    if (vflag_fdotr) virial_fdotr_compute();
  }
  void settings(int narg, char **arg) override
  {
    // `nodrho` (last): the density rate is left to dcmdt/rhosum's continuity update
    nodrho = narg > 1 && strcmp(arg[narg - 1], "nodrho") == 0;
    if (nodrho) narg--;
    // `uniform` (last but nodrho): the density carries the pressure beyond the hydrostatic state
    uniform = narg > 6 && strcmp(arg[narg - 1], "uniform") == 0;
    if (uniform) narg--;
    // `traction STEP SOFT CELL LIFT FILE` (last but uniform, nodrho)
    traction = narg >= 16 && strcmp(arg[narg - 6], "traction") == 0;
    if (traction) {
      trac_step = utils::bnumeric(FLERR, arg[narg - 5], false, lmp);
      trac_soft = utils::numeric(FLERR, arg[narg - 4], false, lmp);
      trac_cell = utils::numeric(FLERR, arg[narg - 3], false, lmp);
      trac_lift = utils::numeric(FLERR, arg[narg - 2], false, lmp);
      trac_file = arg[narg - 1];
      narg -= 6;
    }
    if ((narg != 1 && narg != 6 && narg != 10 && narg != 12)
        || (strcmp(arg[0], "lucy") != 0 && strcmp(arg[0], "wendland") != 0)
        || (narg >= 6 && strcmp(arg[1], "hydro") != 0)
        || (narg >= 10 && strcmp(arg[6], "surface") != 0)
        || (narg == 12 && strcmp(arg[10], "break") != 0)
        || (traction && narg < 10))
      error->all(FLERR, "pair_style dcmdt/sph lucy|wendland [hydro GX GY GZ C [surface BIN "
                 "LAYER OFFSET [break X] [traction STEP SOFT CELL LIFT FILE]] [uniform]] [nodrho]");
    if (traction && (trac_soft <= 0.0 || trac_cell <= 0.0 || trac_lift < 0.0))
      error->all(FLERR, "pair_style dcmdt/sph: traction needs SOFT > 0, CELL > 0, LIFT >= 0");
    frozen = 0;
    wendland = strcmp(arg[0], "wendland") == 0;
    hydro = narg >= 6;
    for (int k = 0; k < 3; k++) g[k] = hydro ? utils::numeric(FLERR, arg[2 + k], false, lmp) : 0.0;
    level = hydro ? utils::numeric(FLERR, arg[5], false, lmp) : 0.0;
    surface = narg >= 10;
    has_break = narg == 12;
    if (has_break) xbreak = utils::numeric(FLERR, arg[11], false, lmp);
    kbreak = -1;                         // no break: no bin is the first past one
    if (surface) {
      const double gn = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
      bin = utils::numeric(FLERR, arg[7], false, lmp);
      layer = utils::numeric(FLERR, arg[8], false, lmp) * gn;
      offset = utils::numeric(FLERR, arg[9], false, lmp) * gn;
      if (bin <= 0.0 || layer <= 0.0 || gn == 0.0)
        error->all(FLERR, "pair_style dcmdt/sph: surface needs BIN > 0, LAYER > 0 and gravity");
      bin_request = bin;
    }
    if (traction && (g[0] != 0.0 || g[1] != 0.0 || g[2] >= 0.0))
      error->all(FLERR, "pair_style dcmdt/sph: traction needs gravity along -z");
  }
  void coeff(int narg, char **arg) override
  {
    if (narg != 6 && narg != 7)
      error->all(FLERR, "pair_coeff I J rho0 c0 viscosity h [SCALE] for dcmdt/sph");
    if (!allocated) allocate();
    int ilo, ihi, jlo, jhi;
    utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
    utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
    const double rho0_one = utils::numeric(FLERR, arg[2], false, lmp);
    const double c0 = utils::numeric(FLERR, arg[3], false, lmp);
    const double visc = utils::numeric(FLERR, arg[4], false, lmp);
    const double h = utils::numeric(FLERR, arg[5], false, lmp);
    const int wall_pair = narg == 7;      // a fluid-wall pair: the types' rho0, c0 kept
    const double sc = wall_pair ? utils::numeric(FLERR, arg[6], false, lmp) : 1.0;
    if (wall_pair && (sc < 0.0 || visc != 0.0))
      error->all(FLERR, "pair_coeff for dcmdt/sph: a wall pair takes viscosity 0, SCALE >= 0");
    for (int i = ilo; i <= ihi; i++) {
      if (!wall_pair) {
        rho0[i] = rho0_one;
        B[i] = c0 * c0 * rho0_one / 7.0;
      }
      for (int j = (jlo > i ? jlo : i); j <= jhi; j++) {
        viscosity[i][j] = visc; cut[i][j] = h; mscale[i][j] = sc; setflag[i][j] = 1;
      }
    }
  }
  void init_style() override
  {
    if (domain->dimension != 3) error->all(FLERR, "pair dcmdt/sph is written for 3d only");
    neighbor->add_request(this);
  }
  double init_one(int i, int j) override
  {
    if (setflag[i][j] == 0) error->all(FLERR, "pair_coeff for dcmdt/sph not set");
    cut[j][i] = cut[i][j];
    viscosity[j][i] = viscosity[i][j];
    mscale[j][i] = mscale[i][j];
    return cut[i][j];
  }
 private:
  // per-particle copies for the pair loop: what a pair reads (p: the pressure term
  // (p - p_h) / rho^2) and what it sums into
  struct alignas(64) In { double x, y, z, vx, vy, vz, rho, p; };
  struct Out { double fx, fy, fz, drho, desph; };
  int wendland = 0, hydro = 0, surface = 0, nodrho = 0;
  double g[3] = {0.0, 0.0, 0.0}, level = 0.0;
  // `surface BIN LAYER OFFSET`: the level follows the fluid's own free surface along x. The
  // axis is cut into bins of about BIN (a whole number of them across a periodic box); in each
  // bin the top of the fluid is the mean height (along -g) of the fluid particles within LAYER
  // of the bin's highest one (only particles whose summation density is at least 0.7 rho0
  // count: a detached drop's is far less), and the level lies OFFSET above it (below it when
  // OFFSET < 0); between bin centres it is interpolated linearly (wrapping across a periodic
  // x), its slope along x entering the exact gradient. A bin without fluid has no level (p_h = 0
  // there); next to one the level is its own bin's, without slope. `break X` (a non-periodic x
  // only): a bin edge falls at X and the level is not interpolated across it, so fluid on one
  // side (the drain tank beyond the flexure's weir) never takes the other side's level (the
  // lumen's). The same table on every rank (sums and maxima over the ranks), rebuilt at every
  // force evaluation.
  double bin = 0.0, bin_request = 0.0, layer = 0.0, offset = 0.0, xlo = 0.0, xbreak = 0.0;
  int nbins = 0, xperiodic = 0, has_break = 0, kbreak = -1;
  std::vector<double> work, top, table;
  static constexpr double EMPTY = -HUGE_VAL;
  int bin_of(double xx) const
  {
    int b = (int) floor((xx - xlo) / bin);
    if (xperiodic) return ((b % nbins) + nbins) % nbins;
    return b < 0 ? 0 : (b >= nbins ? nbins - 1 : b);
  }
  void surface_levels(int nlocal, double **x, const double *rho, const int *type)
  {
    xlo = domain->boxlo[0];
    xperiodic = domain->xperiodic;
    bin = bin_request;
    if (has_break && xperiodic)
      error->all(FLERR, "pair_style dcmdt/sph: surface ... break needs a non-periodic x");
    if (has_break) {                     // whole bins from the break down to below the box
      kbreak = (int) std::max(0.0, ceil((xbreak - xlo) / bin));
      xlo = xbreak - kbreak * bin;
    }
    const double span = domain->boxhi[0] - xlo;
    nbins = xperiodic ? (int) std::max(1.0, floor(span / bin + 0.5)) : (int) ceil(span / bin);
    if (xperiodic) bin = span / nbins;
    if (traction) {                      // its bins only: the level is the fixed one
      if (frozen || update->ntimestep >= trac_step) traction_levels(nlocal, x, rho, type);
      return;
    }
    work.assign(nbins, EMPTY);
    top.assign(nbins, EMPTY);
    for (int k = 0; k < nlocal; k++) {
      const int t = type[k];
      if (!fluid_like(t, rho[k])) continue;
      const int b = bin_of(x[k][0]);
      const double q = -(g[0] * x[k][0] + g[1] * x[k][1] + g[2] * x[k][2]);
      if (q > work[b]) work[b] = q;
    }
    MPI_Allreduce(work.data(), top.data(), nbins, MPI_DOUBLE, MPI_MAX, world);
    work.assign(2 * nbins, 0.0);
    for (int k = 0; k < nlocal; k++) {
      const int t = type[k];
      if (!fluid_like(t, rho[k])) continue;
      const int b = bin_of(x[k][0]);
      const double q = -(g[0] * x[k][0] + g[1] * x[k][1] + g[2] * x[k][2]);
      if (q >= top[b] - layer) { work[b] += q; work[nbins + b] += 1.0; }
    }
    table.assign(2 * nbins, 0.0);
    MPI_Allreduce(work.data(), table.data(), 2 * nbins, MPI_DOUBLE, MPI_SUM, world);
    for (int b = 0; b < nbins; b++)
      table[b] = table[nbins + b] > 0.0 ? table[b] / table[nbins + b] + offset : EMPTY;
    table.resize(nbins);
  }
  // the soft maximum eta_b of each bin's heights (Z_b its highest, S_b the sum), and at the
  // rest step the rest state: read back from FILE by a resumed run, else frozen now and written
  void traction_levels(int nlocal, double **x, const double *rho, const int *type)
  {
    const double gn = -g[2];
    std::vector<double> wk(nbins, -HUGE_VAL);
    potZ.assign(nbins, -HUGE_VAL);
    for (int k = 0; k < nlocal; k++) {
      if (!fluid_like(type[k], rho[k])) continue;
      const double z = x[k][2];
      hats(x[k][0], [&](int b, double w, double) { if (w > 0.0 && z > wk[b]) wk[b] = z; });
    }
    MPI_Allreduce(wk.data(), potZ.data(), nbins, MPI_DOUBLE, MPI_MAX, world);
    wk.assign(nbins, 0.0);
    potS.assign(nbins, 0.0);
    for (int k = 0; k < nlocal; k++) {
      if (!fluid_like(type[k], rho[k])) continue;
      const double z = x[k][2];
      hats(x[k][0], [&](int b, double w, double) { wk[b] += w * exp((z - potZ[b]) / trac_soft); });
    }
    MPI_Allreduce(wk.data(), potS.data(), nbins, MPI_DOUBLE, MPI_SUM, world);
    potEta.assign(nbins, 0.0);
    for (int b = 0; b < nbins; b++)
      if (potS[b] > 0.0) potEta[b] = potZ[b] + trac_soft * log(potS[b]);
    if (frozen) return;
    frozen = 1;
    if (read_rest()) return;
    potL = potEta;
    // each bin's surface area: its columns of CELL x CELL across g that hold fluid
    const double ylo = domain->boxlo[1], spany = domain->boxhi[1] - ylo;
    const int ncy = domain->yperiodic ? (int) std::max(1.0, floor(spany / trac_cell + 0.5))
                                      : (int) ceil(spany / trac_cell);
    const double ccy = spany / ncy;
    const int ncx = (int) ceil(nbins * bin / trac_cell - 1e-9);
    const double ccx = nbins * bin / ncx;
    std::vector<int> cw((size_t) ncx * ncy, 0), cols((size_t) ncx * ncy, 0);
    for (int k = 0; k < nlocal; k++) {
      if (!fluid_like(type[k], rho[k])) continue;
      int cx = (int) floor((x[k][0] - xlo) / ccx), cy = (int) floor((x[k][1] - ylo) / ccy);
      cx = std::min(std::max(cx, 0), ncx - 1); cy = std::min(std::max(cy, 0), ncy - 1);
      cw[(size_t) cx * ncy + cy] = 1;
    }
    MPI_Allreduce(cw.data(), cols.data(), ncx * ncy, MPI_INT, MPI_MAX, world);
    potK.assign(nbins, 0.0);
    for (int cx = 0; cx < ncx; cx++)
      for (int cy = 0; cy < ncy; cy++)
        if (cols[(size_t) cx * ncy + cy]) potK[bin_of(xlo + (cx + 0.5) * ccx)] += ccx * ccy;
    for (int b = 0; b < nbins; b++) potK[b] *= rho0[1] * gn;
    if (comm->me == 0) {
      FILE *fp = fopen(trac_file.c_str(), "w");
      if (!fp) error->one(FLERR, "pair_style dcmdt/sph: cannot write the traction's rest state to {}", trac_file);
      fprintf(fp, "%d\n", nbins);
      for (int b = 0; b < nbins; b++) fprintf(fp, "%.17g %.17g\n", potL[b], potK[b]);
      fclose(fp);
      utils::logmesg(lmp, "dcmdt/sph: the traction's rest state frozen at step {} into {}\n",
                     update->ntimestep, trac_file);
    }
  }
  // the rest state of a run resumed after the rest step (FILE exists); false when there is none
  bool read_rest()
  {
    std::vector<double> buf(2 * (size_t) nbins, 0.0);
    int ok = 0;
    if (comm->me == 0) {
      FILE *fp = fopen(trac_file.c_str(), "r");
      if (fp) {
        int n = 0;
        ok = fscanf(fp, "%d", &n) == 1 && n == nbins;
        for (int b = 0; ok && b < nbins; b++)
          ok = fscanf(fp, "%lf %lf", &buf[2 * b], &buf[2 * b + 1]) == 2;
        fclose(fp);
        if (!ok) error->one(FLERR, "pair_style dcmdt/sph: {} is not this run's traction rest state "
                            "({} bins expected)", trac_file, nbins);
      }
    }
    MPI_Bcast(&ok, 1, MPI_INT, 0, world);
    if (!ok) return false;
    MPI_Bcast(buf.data(), (int) buf.size(), MPI_DOUBLE, 0, world);
    potL.assign(nbins, 0.0); potK.assign(nbins, 0.0);
    for (int b = 0; b < nbins; b++) { potL[b] = buf[2 * b]; potK[b] = buf[2 * b + 1]; }
    if (comm->me == 0)
      utils::logmesg(lmp, "dcmdt/sph: the traction's rest state read from {}\n", trac_file);
    return true;
  }
  // the hat functions of the bin centres at axial position xx: fn(bin, phi, dphi/dx) for the one
  // or two bins whose hat covers xx (beyond the outer centres, and across the break, the own
  // bin's, flat)
  template <class F> void hats(double xx, F &&fn) const
  {
    const double u = (xx - xlo) / bin - 0.5;
    int b0 = (int) floor(u);
    const double f = u - b0;
    const int b1 = b0 + 1;
    if (xperiodic) {
      fn(((b0 % nbins) + nbins) % nbins, 1.0 - f, -1.0 / bin);
      fn(((b1 % nbins) + nbins) % nbins, f, 1.0 / bin);
    } else if (b0 < 0 || b1 >= nbins || (kbreak >= 0 && b1 == kbreak)) {
      fn(bin_of(xx), 1.0, 0.0);
    } else {
      fn(b0, 1.0 - f, -1.0 / bin);
      fn(b1, f, 1.0 / bin);
    }
  }
  // -grad_i U at a fluid particle
  void traction_force(const double *xp, Out &o) const
  {
    const double z = xp[2];
    hats(xp[0], [&](int b, double w, double dw) {
      if (potS[b] <= 0.0) return;
      const double e = exp((z - potZ[b]) / trac_soft) / potS[b];
      const double kf = potK[b] * (potEta[b] - potL[b]);
      o.fz -= kf * w * e;
      o.fx -= kf * dw * e * trac_soft;
    });
  }
  // the level (times |g|) at axial position xx, and its slope along x
  void level_at(double xx, double &lv, double &slope) const
  {
    const double u = (xx - xlo) / bin - 0.5;
    int b = (int) floor(u);
    const double f = u - b;
    int c = b + 1;
    if (xperiodic) {
      b = ((b % nbins) + nbins) % nbins;
      c = ((c % nbins) + nbins) % nbins;
    } else if (b < 0 || c >= nbins) {   // beyond the outer bin centres: that bin's level
      lv = table[b < 0 ? 0 : nbins - 1]; slope = 0.0;
      return;
    } else if (c == kbreak) {            // the break between the two centres: own bin's level
      lv = table[bin_of(xx)]; slope = 0.0;
      return;
    }
    if (table[b] == EMPTY || table[c] == EMPTY) {
      lv = table[bin_of(xx)]; slope = 0.0;
      return;
    }
    lv = table[b] + f * (table[c] - table[b]);
    slope = (table[c] - table[b]) / bin;
  }
  // the hydrostatic state's pressure at x: rho0 |g| depth below the level, 0 above it and
  // without `hydro`
  double hydro_p(int t, const double *xp, double rho_k) const
  {
    if (!hydro) return 0.0;
    if (frozen) {                        // traction: every fluid particle weightless, no clip
      if (!fluid_like(t, rho_k)) return 0.0;
      return rho0[t] * (g[0] * xp[0] + g[1] * xp[1] + g[2] * xp[2] + level);
    }
    double lv = level, slope;
    if (surface && !traction) {
      level_at(xp[0], lv, slope);
      if (lv == EMPTY) return 0.0;
    }
    const double ph = rho0[t] * (g[0] * xp[0] + g[1] * xp[1] + g[2] * xp[2] + lv);
    return ph > 0.0 ? ph : 0.0;
  }
  int fluid_like(int t, double rho_k) const { return rho0[t] != 0.0 && rho_k >= 0.7 * rho0[t]; }
  // `traction`: its settings, whether the rest state is frozen, and per bin: the rest soft
  // maximum L_b, the stiffness K_b, and now Z_b, S_b, eta_b
  int traction = 0, frozen = 0, uniform = 0;
  bigint trac_step = 0;
  double trac_soft = 0.0, trac_cell = 0.0, trac_lift = 0.0;
  std::string trac_file;
  std::vector<double> potZ, potS, potEta, potL, potK;
  double **cut = nullptr, **viscosity = nullptr, **mscale = nullptr;
  double *rho0 = nullptr, *B = nullptr;
  std::vector<In> in;
  std::vector<Out> out;
  void pack(int n)
  {
    if ((int) in.size() < n) { in.resize(n); out.resize(n); }
  }
};

}    // namespace

Pair *dcmdt_create_sph(LAMMPS *lmp)
{
  return new PairDcmdtSph(lmp);
}
