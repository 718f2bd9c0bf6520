# Default scene oe: four CRN cetting tes:
  ionic: {module: courtemanche1998}
  sac: {module: sac}
  &myofilament: {module: sac}
  *myofilament: {module: rice2008, params: [myofilament/rice2008/rrmance_sac.h5}
