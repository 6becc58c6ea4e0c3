/* FMI 3.0 co-simulation interface of the native FMU (FlexArmHorizontalNative3).

   This translation unit includes the FMI 2.0 implementation (fmi2_flexarm.c) with its entry points renamed
   fa2_* (not exported as fmi2*; fmi3_rename.h), and maps the FMI 3.0 functions onto them (fmi3_layer.h, shared
   with the 3-D FMU's fmi3_flexarm3d.c): the same variables (the same generated table, value references
   0..FA_N_VARS-1, plus the independent variable time), the same validation, messages (their FMI function names
   and type names translated to FMI 3.0's), statuses, stepping and FMU state. sources/buildDescription.xml lists
   this file, flexarm_engine.c, flexarm_modal.c, flexarm_api.c and flexarm_vertical.c; do not compile
   fmi2_flexarm.c separately into this library. C99, libm only. */
#include "fmi2Functions.h"

#include "fmi3_rename.h"

#include "fmi2_flexarm.c"

#include "fmi3_layer.h"
