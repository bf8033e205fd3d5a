/* dcmdt: the twin's LAMMPS plugin, one library with its three pair styles and one fix
   (dcmdt.lammps_plugin builds it from this file, pair_dcmdt_drag.cpp, pair_dcmdt_rhosum.cpp,
   pair_dcmdt_sph.cpp and fix_dcmdt_drive.cpp; `plugin load` registers them):
     dcmdt/drag    the no-slip wall drag, the stock dpd/ext/tstat's zero-temperature force
                   to the last bit, without its noise (pair_dcmdt_drag.cpp);
     dcmdt/rhosum  the summation density of sph/rhosum on a half neighbour list
                   (pair_dcmdt_rhosum.cpp), its kernel sph/rhosum's quartic or Wendland's C2;
     dcmdt/sph     the fluid momentum of sph/taitwater/morris, its kernel Lucy's (the stock
                   style to the last bit) or Wendland's C2 (pair_dcmdt_sph.cpp);
     dcmdt/drive   the segment drive's force from a fix's stored columns, fix addforce's
                   additions with atom-style variables to the last bit, without asking for
                   the energy and virial at every step (fix_dcmdt_drive.cpp). */

#include "lammps.h"

// The plugin record LAMMPS' PLUGIN package reads (the struct of its lammpsplugin.h, which the
// lammps wheel does not ship), and the registration of one pair style with it.
extern "C" {
typedef void *(lammpsplugin_factory1)(void *);
typedef void *(lammpsplugin_factory2)(void *, int, char **);
typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    lammpsplugin_factory1 *v1;
    lammpsplugin_factory2 *v2;
  } creator;
  void *handle;
} lammpsplugin_t;
typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);
}

// `version` is the loading LAMMPS' own (the loader compares the two); a pair style's
// `create` takes the LAMMPS instance (v1), a fix's also its arguments (v2)
static void dcmdt_register(const char *version, void *lmp, void *handle, void *regfunc,
                           const char *style, const char *name, const char *info,
                           lammpsplugin_factory1 *pair, lammpsplugin_factory2 *fix)
{
  lammpsplugin_t plugin;
  plugin.version = version;
  plugin.style = style;
  plugin.name = name;
  plugin.info = info;
  plugin.author = "dcmdt developers";
  if (pair) plugin.creator.v1 = pair;
  else plugin.creator.v2 = fix;
  plugin.handle = handle;
  reinterpret_cast<lammpsplugin_regfunc>(regfunc)(&plugin, lmp);
}

static void dcmdt_register_pair(const char *version, void *lmp, void *handle, void *regfunc,
                                const char *name, const char *info, lammpsplugin_factory1 *create)
{
  dcmdt_register(version, lmp, handle, regfunc, "pair", name, info, create, nullptr);
}

namespace LAMMPS_NS {
class Fix;
class Pair;
}

LAMMPS_NS::Pair *dcmdt_create_drag(LAMMPS_NS::LAMMPS *lmp);
LAMMPS_NS::Pair *dcmdt_create_rhosum(LAMMPS_NS::LAMMPS *lmp);
LAMMPS_NS::Pair *dcmdt_create_sph(LAMMPS_NS::LAMMPS *lmp);
LAMMPS_NS::Fix *dcmdt_create_drive(LAMMPS_NS::LAMMPS *lmp, int narg, char **arg);

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  const char *version = static_cast<LAMMPS_NS::LAMMPS *>(lmp)->version;
  dcmdt_register_pair(version, lmp, handle, regfunc, "dcmdt/drag",
                      "dcmdt no-slip wall drag (the dissipative part of dpd/ext/tstat, without noise)",
                      reinterpret_cast<lammpsplugin_factory1 *>(&dcmdt_create_drag));
  dcmdt_register_pair(version, lmp, handle, regfunc, "dcmdt/rhosum",
                      "dcmdt summation density (sph/rhosum's, on a half neighbour list)",
                      reinterpret_cast<lammpsplugin_factory1 *>(&dcmdt_create_rhosum));
  dcmdt_register_pair(version, lmp, handle, regfunc, "dcmdt/sph",
                      "dcmdt fluid momentum (sph/taitwater/morris's, with a Lucy or Wendland C2 kernel)",
                      reinterpret_cast<lammpsplugin_factory1 *>(&dcmdt_create_sph));
  dcmdt_register(version, lmp, handle, regfunc, "fix", "dcmdt/drive",
                 "dcmdt segment drive (fix addforce's additions from a fix's two stored columns)",
                 nullptr, reinterpret_cast<lammpsplugin_factory2 *>(&dcmdt_create_drive));
}
