// The moeps executable: everything is in moeps::app::Run (apps/app.cc).
#include "app.h"

int main(int argc, char** argv) { return moeps::app::Run(argc, argv); }
