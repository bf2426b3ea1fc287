#include "mapalign/scorer.h"
