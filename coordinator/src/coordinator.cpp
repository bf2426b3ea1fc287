#include "mapalign/coordinator.h"
