#include "mapalign/interpreter.h"
