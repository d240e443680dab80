#include "app/motion.h"
