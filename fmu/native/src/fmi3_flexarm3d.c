/* FMI 3.0 co-simulation interface of the native 3-D FMU (FlexArm3DNative3).

   As fmi3_flexarm.c for the horizontal FMU: this translation unit includes the FMI 2.0 implementation of the 3-D
   FMU (fmi2_flexarm3d.c) with its entry points renamed fa2_* (fmi3_rename.h; not exported as fmi2*), and the FMI
   3.0 layer on them (fmi3_layer.h): the same variables (the generated table of fmu/variables3d.py, value
   references 0..FA_N_VARS-1, plus the independent variable time), validation, messages (in FMI 3.0's function
   and type names), strict statuses, stepping and FMU state as FlexArm3DNative. No input derivatives (the joint
   rates come through joint_motion = 1 and the inputs omega1..alpha3). sources/buildDescription.xml lists this
   file, flexarm_engine3d.c, flexarm_engine.c, flexarm_modal.c, flexarm_api.c and flexarm_vertical.c; do not
   compile fmi2_flexarm3d.c separately into this library. C99, libm only. */
#include "fmi2Functions.h"
#include "fmi3_rename.h"

#include "fmi2_flexarm3d.c"

#include "fmi3_layer.h"
