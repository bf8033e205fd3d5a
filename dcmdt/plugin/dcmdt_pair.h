/* dcmdt: what the twin's plugin pair styles share (pair_dcmdt_drag.cpp, pair_dcmdt_rhosum.cpp,
   pair_dcmdt_sph.cpp): no restart, single() or data-file support (the twin's input sets every
   pair style again after read_restart), and the per-type tables a LAMMPS pair style keeps:
   setflag and cutsq, plus the style's own type-pair (n x n) and per-type (n) tables, registered
   in its constructor, allocated at the first pair_coeff and released by its destructor's
   release() (while the style's members still live). */

#pragma once

#include "atom.h"
#include "memory.h"
#include "pair.h"

#include <cmath>

#include <vector>

namespace dcmdt {

// Lucy's kernel gradient over r, dW/dr / r = LUCY_WFD (h - r)^2 / h^7 (the constant and the
// arithmetic of sph/taitwater/morris, so that dcmdt/sph's forces are the stock style's to the
// bit); dcmdt/rhosum's continuity rate takes the same gradient
constexpr double LUCY_WFD = -25.066903536973515383e0;
inline double lucy_wfd(double rsq, double h, double ih, double ihsq)
{
  const double d = h - sqrt(rsq);
  return LUCY_WFD * d * d * ihsq * ihsq * ihsq * ih;
}

class PairBase : public LAMMPS_NS::Pair {
 public:
  explicit PairBase(LAMMPS_NS::LAMMPS *lmp) : Pair(lmp)
  {
    restartinfo = 0;
    single_enable = 0;
    writedata = 0;
  }
 protected:
  // every table, once; a style's destructor calls it (its tables are its members)
  void release()
  {
    if (!allocated) return;
    allocated = 0;
    memory->destroy(setflag);
    memory->destroy(cutsq);
    for (double ***t : pair_tables) memory->destroy(*t);
    for (double **t : type_tables) memory->destroy(*t);
  }
  // a type-pair table (indexed [i][j], 1 <= i, j <= ntypes) and a per-type one ([i])
  void pair_table(double ***t) { pair_tables.push_back(t); }
  void type_table(double **t) { type_tables.push_back(t); }
  // setflag (all 0), cutsq and the registered tables (per-type ones set to 0)
  void allocate()
  {
    allocated = 1;
    const int n = atom->ntypes + 1;
    memory->create(setflag, n, n, "pair:setflag");
    for (int i = 0; i < n; i++)
      for (int j = 0; j < n; j++) setflag[i][j] = 0;
    memory->create(cutsq, n, n, "pair:cutsq");
    for (double ***t : pair_tables) memory->create(*t, n, n, "pair:dcmdt");
    for (double **t : type_tables) {
      memory->create(*t, n, "pair:dcmdt");
      for (int i = 0; i < n; i++) (*t)[i] = 0.0;
    }
  }

 private:
  std::vector<double ***> pair_tables;
  std::vector<double **> type_tables;
};

}    // namespace dcmdt
