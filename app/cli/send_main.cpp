// microsnap-send: streams a camera, a video, images, a recording or the
// panorama virtual camera to `microsnap live` (see app/send.h).
#include <string>
#include <vector>

#include "app/send/send.h"

int main(int argc, char** argv) {
  return microsnap::app::runSendCommand(std::vector<std::string>(argv + 1, argv + argc));
}
