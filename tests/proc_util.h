/* proc_util.h: moved to support/proc.h (the tests support library); kept for the tests
 * that still include it by this name. */
#include "support/proc.h"
