// termios2/BOTHER: arbitrary baud rates on Linux. Kept in its own translation unit because the
// kernel's <asm/termbits.h> defines a `struct termios` that clashes with glibc's <termios.h>.
#include <asm/ioctls.h>
#include <asm/termbits.h>
#include <cerrno>

#include "daemon/serial/serial_port.h"

extern "C" int ioctl(int fd, unsigned long request, ...);  // from <sys/ioctl.h>, which clashes too

namespace kestrel::daemon::detail {

int set_custom_baud(int fd, int baud) {
  struct termios2 tio {};
  if (ioctl(fd, TCGETS2, &tio) != 0) return errno;
  tio.c_cflag &= ~static_cast<tcflag_t>(CBAUD);
  tio.c_cflag |= BOTHER;
  tio.c_ispeed = static_cast<speed_t>(baud);
  tio.c_ospeed = static_cast<speed_t>(baud);
  if (ioctl(fd, TCSETS2, &tio) != 0) return errno;
  return 0;
}

}  // namespace kestrel::daemon::detail
