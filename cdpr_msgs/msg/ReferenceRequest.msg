# Flow control of the feed-forward stream (cdpr_model.control.streaming): the PID controller asks the
# feed-forward for the references it lacks, every few ticks of progress and on a wall-clock period, so
# the stream follows the controller (not a clock) and a lost or unanswered request is simply asked again.

std_msgs/Header header   # stamp: when the controller asked (its clock)
uint64 present           # feed-forward tick alpha of the controller's newest actuator state (0 before any)
uint64 needed            # first feed-forward tick at or after `present` the controller holds no reference for
