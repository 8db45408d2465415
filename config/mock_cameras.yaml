# mock_cameras private params (~...): the mock robot's two eyes.
width: 640                # MiRo-E's default 640x360 ("frame=360w")
height: 360
rate: 15.0                # Hz per camera
jpeg_quality: 80
person_view:              # the person stands in front of the robot's body
  distance: 0.4           # m from the cameras to the face
  face_height: 0.42       # m above the floor (kneeling or sitting by the robot)
  face_size: 0.2          # m, chin to crown: each photo is cropped round its face and sized so the face spans this
  photo_height: 0.55      # m a whole photo spans when no single face is found in it
  sway: 0.05              # m sideways, slowly
  sway_period: 9.0
  photo_period: 6.0       # s each of the persona's photos is shown
  # walk: {start: 5.0, speed: 0.04, distance: 0.4}  # instead of keeping in front of the body: the person
  #                       # stays where they stood on arriving and, start s later, walks sideways
  #                       # (speed m/s, + to the robot's left as it was then) for distance m
ball:                     # the blue ball: where it is comes from mock_miro's world (mock.yaml world.ball,
  diameter: 0.055         # mock/set_ball, rolling) on mock/ball; this is its size, m
