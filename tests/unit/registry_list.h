/* The effect list of test_registry.c: the real one plus one line. */
#include "../../common/effects/list.h"
SF_EFFECT(test_repulsion)
