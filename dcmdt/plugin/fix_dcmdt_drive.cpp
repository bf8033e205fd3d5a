/* dcmdt: the segment drive's per-atom force, added from the columns a fix stores, as a LAMMPS
   plugin fix (docs/engine.md 6).

   fix ID GROUP dcmdt/drive SOURCE

   SOURCE: the ID of a fix with a per-atom array of two columns (the twin's
   `fix drive_state driven store/state N v_fy_drive v_fz_drive`). At every step's post_force
   (and at setup, as fix addforce does under verlet) each atom of GROUP gets
     f_x += 0.0, f_y += SOURCE[1], f_z += SOURCE[2],
   the additions `fix addforce 0.0 v_fy v_fz` makes with the atom-style variables
   `v_fy = f_SOURCE[1]`, `v_fz = f_SOURCE[2]`, in the same order, so the forces and the
   trajectories are the same to the last bit (tests/test_plugin.py). What it saves: fix
   addforce with atom-style variables evaluates them at every step, and in doing so asks
   LAMMPS for the energy and the virial at every step, which the pair styles then tally for
   every pair (measured 2026-12-24: the tallies 5-6 % of a quick step in a profile, the step
   x 0.88 without them on one rank, docs/engine.md 6). This fix reads
   the stored columns and asks for neither. It has no energy, virial or restart data (nor
   has the twin's addforce: fix_modify energy and virial are off by default). */

#include "atom.h"
#include "error.h"
#include "fix.h"
#include "modify.h"
#include "update.h"
#include "utils.h"

#include <string>

using namespace LAMMPS_NS;

namespace {

class FixDcmdtDrive : public Fix {
 public:
  FixDcmdtDrive(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg)
  {
    if (narg != 4) error->all(FLERR, "fix dcmdt/drive: fix ID GROUP dcmdt/drive SOURCE_FIX_ID");
    source_id = arg[3];
    dynamic_group_allow = 0;
  }
  int setmask() override { return FixConst::POST_FORCE; }
  void init() override
  {
    source = modify->get_fix_by_id(source_id);
    if (!source)
      error->all(FLERR, "fix dcmdt/drive: no fix with ID {} to take the forces from", source_id);
    if (!source->peratom_flag || source->size_peratom_cols != 2)
      error->all(FLERR, "fix dcmdt/drive: fix {} must store a per-atom array of two columns "
                 "(f_y, f_z)", source_id);
    if (!utils::strmatch(update->integrate_style, "^verlet"))
      error->all(FLERR, "fix dcmdt/drive: written for run_style verlet only");
  }
  void setup(int vflag) override { post_force(vflag); }
  void post_force(int) override
  {
    double **f = atom->f;
    const int *mask = atom->mask;
    const int nlocal = atom->nlocal;
    double **stored = source->array_atom;
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & groupbit) {
        f[i][0] += 0.0;
        f[i][1] += stored[i][0];
        f[i][2] += stored[i][1];
      }
  }

 private:
  std::string source_id;
  Fix *source = nullptr;
};

}    // namespace

Fix *dcmdt_create_drive(LAMMPS *lmp, int narg, char **arg)
{
  return new FixDcmdtDrive(lmp, narg, arg);
}
