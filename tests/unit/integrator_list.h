/* The integrator list of test_integrator_registry.c: the real one plus one line. */
#include "../../common/integrators/list.h"
SF_INTEGRATOR(test_euler)
