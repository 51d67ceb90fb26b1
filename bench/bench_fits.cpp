// Placeholder: the FITS benchmark lands with core/io.
int main() { return 0; }
