/* The plugin record LAMMPS' PLUGIN package reads (the struct of its lammpsplugin.h, which the
   lammps wheel does not ship), and the registration of one pair style with it. Included by the
   twin's plugin (pair_dcmdt_drag.cpp) and by the benchmark prototypes (benchmarks/prototypes/);
   dcmdt.lammps_plugin builds the twin's plugin again when this file changes. */
#ifndef DCMDT_PLUGIN_RECORD_H
#define DCMDT_PLUGIN_RECORD_H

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

// `version` is the loading LAMMPS' own (the loader compares the two); `create` makes the style
inline void dcmdt_register_pair(const char *version, void *lmp, void *handle, void *regfunc,
                                const char *name, const char *info, lammpsplugin_factory1 *create)
{
  lammpsplugin_t plugin;
  plugin.version = version;
  plugin.style = "pair";
  plugin.name = name;
  plugin.info = info;
  plugin.author = "dcmdt developers";
  plugin.creator.v1 = create;
  plugin.handle = handle;
  reinterpret_cast<lammpsplugin_regfunc>(regfunc)(&plugin, lmp);
}

#endif
