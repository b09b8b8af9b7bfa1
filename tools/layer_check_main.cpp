// The main() of the layer link checks (src/CMakeLists.txt): linked with one layer's whole
// archive and only that layer's declared dependencies, it builds only if the layer calls
// nothing outside them. Never run.
int main() { return 0; }
