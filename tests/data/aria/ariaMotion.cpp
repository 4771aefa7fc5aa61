// ARIA's own motion API against a Pioneer (or `difnav emulate`): move(300), setHeading(0),
// setDeltaHeading(-90), setRotVel(20) for 3 s. Prints "POSE <step> x y th" (mm, mm, deg) after each,
// once ARIA's isMoveDone()/isHeadingDone() say the command is done and the robot is stopped.
// Built and run by tests/test_external_robots.py when DIFNAV_ARIA names an ARIA build.
#include "Aria/Aria.h"
#include <cstdio>

static bool waitFor(ArRobot &robot, bool (*done)(ArRobot &), int ms)
{
  for (int t = 0; t < ms; t += 50) {
    robot.lock();
    bool ok = done(robot) && robot.isStopped();
    robot.unlock();
    if (ok && t > 200) return true;
    ArUtil::sleep(50);
  }
  return false;
}

static bool moveDone(ArRobot &r) { return r.isMoveDone(); }
static bool headingDone(ArRobot &r) { return r.isHeadingDone(); }
static bool always(ArRobot &) { return true; }

static void pose(ArRobot &robot, const char *step)
{
  ArUtil::sleep(300);
  robot.lock();
  std::printf("POSE %s %.1f %.1f %.2f\n", step, robot.getX(), robot.getY(), robot.getTh());
  std::fflush(stdout);
  robot.unlock();
}

int main(int argc, char **argv)
{
  Aria::init();
  ArRobot robot;
  ArArgumentParser parser(&argc, argv);
  parser.loadDefaultArguments();
  ArRobotConnector connector(&parser, &robot);
  if (!connector.connectRobot() || !Aria::parseArgs()) {
    std::printf("FAIL connect\n");
    Aria::exit(2);
  }
  robot.runAsync(true);
  robot.lock();
  robot.enableMotors();
  robot.move(300);
  robot.unlock();
  if (!waitFor(robot, moveDone, 15000)) { std::printf("FAIL move\n"); Aria::exit(3); }
  pose(robot, "move");
  robot.lock(); robot.setHeading(0); robot.unlock();
  if (!waitFor(robot, headingDone, 10000)) { std::printf("FAIL head\n"); Aria::exit(3); }
  pose(robot, "head");
  robot.lock(); robot.setDeltaHeading(-90); robot.unlock();
  if (!waitFor(robot, headingDone, 10000)) { std::printf("FAIL dhead\n"); Aria::exit(3); }
  pose(robot, "dhead");
  robot.lock(); robot.setRotVel(20); robot.unlock();
  ArUtil::sleep(3000);
  robot.lock(); robot.setRotVel(0); robot.unlock();
  if (!waitFor(robot, always, 10000)) { std::printf("FAIL rotate\n"); Aria::exit(3); }
  pose(robot, "rotate");
  robot.stopRunning();
  robot.waitForRunExit();
  Aria::exit(0);
  return 0;
}
