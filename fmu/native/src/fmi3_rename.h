/* Renames the FMI 2.0 entry points fmi2* to fa2_* (not exported) before an FMI 2.0 implementation
   (fmi2_flexarm.c, fmi2_flexarm3d.c) is included into its FMI 3.0 translation unit (fmi3_flexarm.c,
   fmi3_flexarm3d.c); fmi3_layer.h then implements the FMI 3.0 functions on the fa2_* ones. Include after
   fmi2Functions.h and before the FMI 2.0 implementation. */
#ifndef FMI3_RENAME_H
#define FMI3_RENAME_H

#undef fmi2GetTypesPlatform
#undef fmi2GetVersion
#undef fmi2SetDebugLogging
#undef fmi2Instantiate
#undef fmi2FreeInstance
#undef fmi2SetupExperiment
#undef fmi2EnterInitializationMode
#undef fmi2ExitInitializationMode
#undef fmi2Terminate
#undef fmi2Reset
#undef fmi2GetReal
#undef fmi2GetInteger
#undef fmi2GetBoolean
#undef fmi2GetString
#undef fmi2SetReal
#undef fmi2SetInteger
#undef fmi2SetBoolean
#undef fmi2SetString
#undef fmi2GetFMUstate
#undef fmi2SetFMUstate
#undef fmi2FreeFMUstate
#undef fmi2SerializedFMUstateSize
#undef fmi2SerializeFMUstate
#undef fmi2DeSerializeFMUstate
#undef fmi2GetDirectionalDerivative
#undef fmi2SetRealInputDerivatives
#undef fmi2GetRealOutputDerivatives
#undef fmi2DoStep
#undef fmi2CancelStep
#undef fmi2GetStatus
#undef fmi2GetRealStatus
#undef fmi2GetIntegerStatus
#undef fmi2GetBooleanStatus
#undef fmi2GetStringStatus
#define fmi2GetTypesPlatform fa2_GetTypesPlatform
#define fmi2GetVersion fa2_GetVersion
#define fmi2SetDebugLogging fa2_SetDebugLogging
#define fmi2Instantiate fa2_Instantiate
#define fmi2FreeInstance fa2_FreeInstance
#define fmi2SetupExperiment fa2_SetupExperiment
#define fmi2EnterInitializationMode fa2_EnterInitializationMode
#define fmi2ExitInitializationMode fa2_ExitInitializationMode
#define fmi2Terminate fa2_Terminate
#define fmi2Reset fa2_Reset
#define fmi2GetReal fa2_GetReal
#define fmi2GetInteger fa2_GetInteger
#define fmi2GetBoolean fa2_GetBoolean
#define fmi2GetString fa2_GetString
#define fmi2SetReal fa2_SetReal
#define fmi2SetInteger fa2_SetInteger
#define fmi2SetBoolean fa2_SetBoolean
#define fmi2SetString fa2_SetString
#define fmi2GetFMUstate fa2_GetFMUstate
#define fmi2SetFMUstate fa2_SetFMUstate
#define fmi2FreeFMUstate fa2_FreeFMUstate
#define fmi2SerializedFMUstateSize fa2_SerializedFMUstateSize
#define fmi2SerializeFMUstate fa2_SerializeFMUstate
#define fmi2DeSerializeFMUstate fa2_DeSerializeFMUstate
#define fmi2GetDirectionalDerivative fa2_GetDirectionalDerivative
#define fmi2SetRealInputDerivatives fa2_SetRealInputDerivatives
#define fmi2GetRealOutputDerivatives fa2_GetRealOutputDerivatives
#define fmi2DoStep fa2_DoStep
#define fmi2CancelStep fa2_CancelStep
#define fmi2GetStatus fa2_GetStatus
#define fmi2GetRealStatus fa2_GetRealStatus
#define fmi2GetIntegerStatus fa2_GetIntegerStatus
#define fmi2GetBooleanStatus fa2_GetBooleanStatus
#define fmi2GetStringStatus fa2_GetStringStatus

#endif
