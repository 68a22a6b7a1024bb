/* The test models compile as FMI 2.0 (default) or, with -DFMI3, as FMI 3.0. */
#ifdef FMI3
#include "fmi3_template.h"
#else
#include "fmi2_template.h"
#endif
