#!/usr/bin/python3
"""Bad camera frames are refused, counted, and change nothing; the node keeps seeing good frames."""
import os
import struct
import time
import unittest

import rospy
import rostest
from miro_rl_msgs.msg import Faces, VisionStatus
from sensor_msgs.msg import CompressedImage

from helpers import Latest, report, wait_for


def photo():
    d = os.environ.get("MIRO_RL_TEST_IMAGES")
    if not d:
        raise AssertionError("MIRO_RL_TEST_IMAGES is not set (scripts/test.sh sets it after scripts/fetch-models.sh)")
    with open(os.path.join(d, "obama2.jpg"), "rb") as f:
        return f.read()


def with_size(jpeg, width, height):
    """The same JPEG with its frame header (SOF0/SOF2) claiming another size."""
    i = 2
    while i + 4 <= len(jpeg):
        if jpeg[i] != 0xFF:
            raise AssertionError("not a marker at %d" % i)
        marker = jpeg[i + 1]
        length = struct.unpack(">H", jpeg[i + 2:i + 4])[0]
        if marker in (0xC0, 0xC1, 0xC2):
            return jpeg[:i + 5] + struct.pack(">HH", height, width) + jpeg[i + 9:]
        i += 2 + length
    raise AssertionError("no frame header")


class VisionBadInput(unittest.TestCase):
    def test_bad_frames_are_refused_and_good_ones_still_seen(self):
        status = Latest("vision/status", VisionStatus)
        faces = Latest("faces", Faces)
        left = rospy.Publisher("sensors/caml/compressed", CompressedImage, queue_size=20)
        right = rospy.Publisher("sensors/camr/compressed", CompressedImage, queue_size=20)
        self.assertTrue(wait_for(lambda: status.msg is not None and left.get_num_connections() > 0
                                 and right.get_num_connections() > 0, 60), "the vision node did not come up")
        good = photo()
        bad = [
            ("empty", "jpeg", b""),
            ("truncated", "jpeg", good[:len(good) // 2]),
            ("corrupt", "jpeg", b"\xff\xd8\xff\xe0" + os.urandom(5000)),
            ("oversized", "jpeg", with_size(good, 20000, 20000)),
            ("wrong format", "png", good),
            ("not a jpeg", "jpeg", b"GIF89a" + os.urandom(100)),
        ]
        before = status.msg.refused
        for i, (name, fmt, data) in enumerate(bad):
            m = CompressedImage(format=fmt, data=data)
            m.header.stamp = rospy.Time.now()
            (left if i % 2 == 0 else right).publish(m)
            time.sleep(0.3)
        self.assertTrue(wait_for(lambda: status.msg.refused - before >= len(bad), 10),
                        "refused %d of %d bad frames" % (status.msg.refused - before, len(bad)))
        report("vision refused %d bad frames; last: %s" % (status.msg.refused - before, status.msg.last_refusal))
        self.assertEqual(status.msg.processed, 0, "a bad frame was processed")
        self.assertEqual(faces.count, 0, "a bad frame produced faces")
        # A good frame after all that: decoded, and the face in it found.
        for _ in range(5):
            m = CompressedImage(format="jpeg", data=good)
            m.header.stamp = rospy.Time.now()
            left.publish(m)
            time.sleep(0.3)
        self.assertTrue(wait_for(lambda: any(f.faces for _, f in faces.all), 15), "no face found in the good frame")
        f = next(f for _, f in faces.all if f.faces)
        report("after the bad frames: a good frame gave %d face(s), first box %s, id %r" % (
            len(f.faces), [round(v) for v in f.faces[0].bbox], f.faces[0].id))
        self.assertEqual(f.camera, "left")
        self.assertGreater(f.header.stamp.to_sec(), 0)
        self.assertTrue(wait_for(lambda: status.msg.processed >= 1, 5))


if __name__ == "__main__":
    rospy.init_node("vision_bad_input_check")
    rostest.rosrun("miro_rl", "vision_bad_input", VisionBadInput)
