/* The flow list of test_flow_registry.c: the real one plus one line. */
#include "../../common/flows/list.h"
SF_FLOW(test_cosine)
