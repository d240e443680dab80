#include "graph/orientation_tracker.h"
