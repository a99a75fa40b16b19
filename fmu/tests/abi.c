/* ABI proof: the official FMI 2.0 declarations and the cbindgen-generated
 * declarations of comanip-fmu's exports in one translation unit. Any mismatch of a
 * parameter or return type is a "conflicting types" error under -Werror.
 * Built by tests/test_fmu_abi.py: gcc -Wall -Wextra -Werror -c abi.c
 *   -I <fmpy>/c-code -I target/fmu-test/abi */
#undef FMI2_FUNCTION_PREFIX
#include "fmi2Functions.h"
#include "comanip_fmu.h"

/* Every function must exist with the standard's type: take their addresses
 * through the standard's function types. */
#define CHECK(f) f##TYPE *p_##f = f;
CHECK(fmi2GetTypesPlatform) CHECK(fmi2GetVersion) CHECK(fmi2SetDebugLogging)
CHECK(fmi2Instantiate) CHECK(fmi2FreeInstance) CHECK(fmi2SetupExperiment)
CHECK(fmi2EnterInitializationMode) CHECK(fmi2ExitInitializationMode)
CHECK(fmi2Terminate) CHECK(fmi2Reset) CHECK(fmi2GetReal) CHECK(fmi2GetInteger)
CHECK(fmi2GetBoolean) CHECK(fmi2GetString) CHECK(fmi2SetReal) CHECK(fmi2SetInteger)
CHECK(fmi2SetBoolean) CHECK(fmi2SetString) CHECK(fmi2GetFMUstate) CHECK(fmi2SetFMUstate)
CHECK(fmi2FreeFMUstate) CHECK(fmi2SerializedFMUstateSize) CHECK(fmi2SerializeFMUstate)
CHECK(fmi2DeSerializeFMUstate) CHECK(fmi2GetDirectionalDerivative)
CHECK(fmi2SetRealInputDerivatives) CHECK(fmi2GetRealOutputDerivatives) CHECK(fmi2DoStep)
CHECK(fmi2CancelStep) CHECK(fmi2GetStatus) CHECK(fmi2GetRealStatus)
CHECK(fmi2GetIntegerStatus) CHECK(fmi2GetBooleanStatus) CHECK(fmi2GetStringStatus)

/* Layout of the callback struct the Rust side reads (5 pointers). */
_Static_assert(sizeof(fmi2CallbackFunctions) == 5 * sizeof(void *), "callbacks layout");
_Static_assert(sizeof(fmi2Status) == sizeof(unsigned int), "fmi2Status size");
