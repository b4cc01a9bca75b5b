/* Not firmware: an image that links malloc, so that the no-heap check in
 * firmware_check.cmake can be shown to refuse one (embedded.check_refuses_malloc). */
#include <stdlib.h>

volatile void* skewmag_probe_block;

int main(void) {
  skewmag_probe_block = malloc(64);
  for (;;) {
  }
}
