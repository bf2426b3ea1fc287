#include "mapalign/hypothesizer.h"
