#!/usr/bin/python3
"""Eyes end to end: the mock robot shows its personas' real face photos on its two cameras and
publishes no `person` itself; the vision node (not the mock) names the enrolled ones (alice and
bob) on `person`, the engagement learner learns in each one's own table, and an unenrolled face
(carol) engages as `_guest`. Also: the ball placed in the mock's world is seen, faces and balls
carry stamped headers, and no person is ever named while someone else stands there. It watches
until everything it checks has happened (each enrolled person named often, the guest seen, the
ball seen, every table, the guest's too, learning), at most `~duration` seconds."""
import os
import time
import unittest

import rospy
import rostest
import yaml
from miro_rl_msgs.msg import Ball, EngagementAction, EngagementStatus, Faces, Person
from std_msgs.msg import String
from std_srvs.srv import Trigger

from helpers import report, wait_for


class Timeline:
    """Who the mock says stands in front of the robot (`mock/present`), with the times it changed."""

    def __init__(self):
        self.changes = []  # (time, name or "")
        rospy.Subscriber("mock/present", String, self._on)

    def _on(self, m):
        self.changes.append((time.time(), m.data))

    def stable_at(self, t, margin):
        """The person present from t - margin to t + margin, or None when it changed in between."""
        who = None
        for tc, name in self.changes:
            if tc <= t - margin:
                who = name
            elif tc <= t + margin:
                return None
        return who

    def confusion(self, persons):
        """(who stood there, id published) -> count, over the person messages at which the persona
        did not change within a second either side."""
        out = {}
        for t, m, _ in list(persons):
            who = self.stable_at(t, 1.0)
            if who is not None:
                out[(who, m.id)] = out.get((who, m.id), 0) + 1
        return out


class Vision(unittest.TestCase):
    def test_vision_names_people_and_engagement_follows(self):
        duration = rospy.get_param("~duration", 180.0)
        data_dir = rospy.get_param("~data_dir")
        enrolled = rospy.get_param("~enrolled")          # persona name -> gallery id
        guests = rospy.get_param("~guests")              # persona names not in the gallery
        timeline = Timeline()
        persons, faces, balls, actions = [], [], [], []
        learned = set()                                  # tables seen non-zero on engagement/status
        rospy.Subscriber("person", Person, lambda m: persons.append((time.time(), m, m._connection_header["callerid"])))
        rospy.Subscriber("faces", Faces, lambda m: faces.append(m))
        rospy.Subscriber("ball", Ball, lambda m: balls.append(m))
        rospy.Subscriber("engagement/action", EngagementAction, lambda m: actions.append(m))

        def on_status(m):
            if m.person and any(v != 0 for v in m.q):
                learned.add(m.person)
        rospy.Subscriber("engagement/status", EngagementStatus, on_status)
        self.assertTrue(wait_for(lambda: persons, 60), "no person message within 60 s")

        tables = list(enrolled.values()) + ["_guest"]

        def everything_seen():
            c = timeline.confusion(persons)
            engaged = [m.person for m in list(actions)]
            return (all(c.get((who, pid), 0) > 10 for who, pid in enrolled.items())
                    and all(c.get((who, "_guest"), 0) > 5 for who in guests)
                    and any(b.seen for b in list(balls))
                    and all(engaged.count(pid) > 3 for pid in enrolled.values())
                    and "_guest" in engaged
                    and all(pid in learned for pid in tables))
        start = time.time()
        wait_for(everything_seen, duration, step=0.5)    # the assertions below say what is missing
        report("watched %.0f s (at most %.0f) until everything checked had happened" % (time.time() - start, duration))

        # Only the vision node speaks on `person`.
        callers = sorted(set(c for _, _, c in persons))
        report("person publishers: %s; %d person messages" % (", ".join(callers), len(persons)))
        self.assertTrue(all(c.endswith("/vision") for c in callers), callers)

        # Confusion: who stood there (persona) against the id published, where the persona did not
        # change within a second either side of the message.
        confusion = timeline.confusion(persons)
        for (who, pid), n in sorted(confusion.items()):
            report("  present %-6s -> person %-7s x%d" % (who or "-", pid, n))
        for who, pid in confusion:
            if who in enrolled:
                self.assertIn(pid, (enrolled[who], "_guest"), "%s was named %s" % (who, pid))
            else:
                self.assertEqual(pid, "_guest", "%s (not enrolled, or nobody) was named %s" % (who or "nobody", pid))
        for who, pid in enrolled.items():
            right = confusion.get((who, pid), 0)
            as_guest = confusion.get((who, "_guest"), 0)
            report("  %s recognised as %s in %d of %d messages" % (who, pid, right, right + as_guest))
            self.assertGreater(right, 10, "%s was hardly ever recognised" % who)
            self.assertGreater(right, 4 * as_guest, "%s was too often taken for a guest" % who)
        for who in guests:
            self.assertGreater(confusion.get((who, "_guest"), 0), 5, "%s was not seen as a guest" % who)

        # Faces and balls: stamped, per camera, and the ball in the mock's world was seen.
        self.assertTrue(faces, "no faces message")
        self.assertTrue(all(f.header.stamp.to_sec() > 0 and f.camera in ("left", "right") for f in faces))
        seen = [b for b in balls if b.seen]
        report("faces messages %d (%d with a face); ball messages %d (%d seen)" % (
            len(faces), sum(1 for f in faces if f.faces), len(balls), len(seen)))
        self.assertTrue(seen, "the ball was never seen")
        self.assertTrue(all(b.range > 0 and abs(b.bearing) < 1.2 for b in seen))

        # Engagement: each enrolled person learned in their own table, the stranger as _guest.
        engaged = {}
        for m in actions:
            engaged[m.person] = engaged.get(m.person, 0) + 1
        report("engagement actions per table: %s" % engaged)
        for pid in enrolled.values():
            self.assertGreater(engaged.get(pid, 0), 3, "no episode with %s" % pid)
        self.assertGreater(engaged.get("_guest", 0), 0, "the unenrolled face did not engage as _guest")
        save = rospy.ServiceProxy("engagement_learner/save", Trigger)
        save.wait_for_service(10)
        self.assertTrue(save().success)
        report("tables seen learning on engagement/status: %s" % sorted(learned))
        for pid in tables:
            path = os.path.join(data_dir, "engagement_%s.yaml" % pid)
            with open(path) as fh:
                q = yaml.safe_load(fh)["q"]
            self.assertTrue(any(v != 0 for row in q for v in row), "%s learned nothing" % pid)


if __name__ == "__main__":
    rospy.init_node("vision_check")
    rostest.rosrun("miro_rl", "vision", Vision)
