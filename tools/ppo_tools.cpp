// tools/ppo_tools.cpp: the tools' plain functions, compiled once (tools/ppo_tools.hpp says why).
#define PPO_TOOLS_IMPLEMENTATION
#include "tools/ppo_tools.hpp"
