/* Shared by the FMI 3.0 glue files. */
#ifndef FMI3_GLUE_H
#define FMI3_GLUE_H

#include "fmi3Functions.h"

/* Log "<fn> is not supported" on the instance (if any) and return fmi3Error. */
fmi3Status fmi3_unsupported(fmi3Instance instance, const char *fn);

#endif
