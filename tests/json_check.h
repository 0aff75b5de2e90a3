/* json_check.h: moved to support/json_check.h (the tests support library); kept for the
 * tests that still include it by this name. */
#include "support/json_check.h"
