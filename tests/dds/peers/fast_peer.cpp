// A ROS 2-shaped DDS peer on Debian's Fast DDS 2.9, for aiorobo's interop tests.
//
// usage: fast_peer PROFILE_XML MODE DOMAIN [COUNT]
//   talker          publish std_msgs/String "fast says N" on rt/chatter every 20 ms, N from 0,
//                   once a reader is matched (like a ROS talker: a late match misses some)
//   listener        print the data of COUNT std_msgs/String samples from rt/chatter
//   image_talker    publish COUNT 640x480 rgb8 sensor_msgs/Image on rt/image (pixel i = i % 251)
//   image_listener  print "WxH encoding frame size checksum" of COUNT images from rt/image
// The participant comes from the profile "loopback" of PROFILE_XML (the tests' loopback-only
// one: UDPv4 on 127.0.0.1, initial peers 127.0.0.1, no multicast). Every line is flushed.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "fast_typesPubSubTypes.h"

using namespace eprosima::fastdds::dds;
using std_msgs::msg::dds_::String_;
using sensor_msgs::msg::dds_::Image_;

static void sleep_ms(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

static DataWriterQos writer_qos(int depth)
{
  DataWriterQos q = DATAWRITER_QOS_DEFAULT;
  q.reliability().kind = RELIABLE_RELIABILITY_QOS;
  q.durability().kind = VOLATILE_DURABILITY_QOS;
  q.history().kind = KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  return q;
}

static DataReaderQos reader_qos(int depth)
{
  DataReaderQos q = DATAREADER_QOS_DEFAULT;
  q.reliability().kind = RELIABLE_RELIABILITY_QOS;
  q.durability().kind = VOLATILE_DURABILITY_QOS;
  q.history().kind = KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  return q;
}

static void wait_matched(DataWriter* wr)
{
  PublicationMatchedStatus st;
  do { sleep_ms(10); wr->get_publication_matched_status(st); } while (st.current_count == 0);
  sleep_ms(100);
}

int main(int argc, char** argv)
{
  if (argc < 4) { std::fprintf(stderr, "usage: %s PROFILE_XML MODE DOMAIN [COUNT]\n", argv[0]); return 2; }
  std::string mode = argv[2];
  int domain = std::atoi(argv[3]);
  int count = argc > 4 ? std::atoi(argv[4]) : 5;
  auto factory = DomainParticipantFactory::get_instance();
  if (factory->load_XML_profiles_file(argv[1]) != ReturnCode_t::RETCODE_OK) { std::fprintf(stderr, "bad profile\n"); return 2; }
  DomainParticipant* pp = factory->create_participant_with_profile(domain, "loopback");
  if (!pp) { std::fprintf(stderr, "no participant\n"); return 2; }
  TypeSupport string_type(new std_msgs::msg::dds_::String_PubSubType());
  TypeSupport image_type(new sensor_msgs::msg::dds_::Image_PubSubType());
  string_type.register_type(pp);
  image_type.register_type(pp);
  Publisher* pub = pp->create_publisher(PUBLISHER_QOS_DEFAULT);
  Subscriber* sub = pp->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
  if (mode == "talker") {
    Topic* topic = pp->create_topic("rt/chatter", string_type.get_type_name(), TOPIC_QOS_DEFAULT);
    DataWriter* wr = pub->create_datawriter(topic, writer_qos(10));
    std::printf("ready\n"); std::fflush(stdout);
    wait_matched(wr);
    std::printf("matched\n"); std::fflush(stdout);
    for (int i = 0; i < 3000; i++) {
      String_ msg;
      msg.data("fast says " + std::to_string(i));
      wr->write(&msg);
      sleep_ms(20);
    }
  } else if (mode == "listener") {
    Topic* topic = pp->create_topic("rt/chatter", string_type.get_type_name(), TOPIC_QOS_DEFAULT);
    DataReader* rd = sub->create_datareader(topic, reader_qos(10));
    std::printf("ready\n"); std::fflush(stdout);
    int got = 0;
    while (got < count) {
      String_ msg;
      SampleInfo info;
      if (rd->take_next_sample(&msg, &info) == ReturnCode_t::RETCODE_OK) {
        if (info.valid_data) { std::printf("%s\n", msg.data().c_str()); std::fflush(stdout); got++; }
      } else {
        sleep_ms(5);
      }
    }
  } else if (mode == "image_talker") {
    Topic* topic = pp->create_topic("rt/image", image_type.get_type_name(), TOPIC_QOS_DEFAULT);
    DataWriter* wr = pub->create_datawriter(topic, writer_qos(5));
    std::printf("ready\n"); std::fflush(stdout);
    wait_matched(wr);
    for (int i = 0; i < count; i++) {
      if (i == 0) sleep_ms(500);  // a reader that matched late still gets every image
      Image_ im;
      im.header().frame_id("fast_camera");
      im.height(480); im.width(640); im.encoding("rgb8"); im.step(640 * 3);
      std::vector<uint8_t> pixels(640 * 480 * 3);
      for (size_t k = 0; k < pixels.size(); k++) pixels[k] = static_cast<uint8_t>(k % 251);
      im.data(pixels);
      wr->write(&im);
      sleep_ms(50);
    }
    std::printf("sent %d\n", count); std::fflush(stdout);
    sleep_ms(30000);
  } else if (mode == "image_listener") {
    Topic* topic = pp->create_topic("rt/image", image_type.get_type_name(), TOPIC_QOS_DEFAULT);
    DataReader* rd = sub->create_datareader(topic, reader_qos(5));
    std::printf("ready\n"); std::fflush(stdout);
    int got = 0;
    while (got < count) {
      Image_ im;
      SampleInfo info;
      if (rd->take_next_sample(&im, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        unsigned long long sum = 0;
        const std::vector<uint8_t>& d = im.data();
        for (size_t k = 0; k < d.size(); k++) sum += d[k] * static_cast<unsigned long long>(k % 7 + 1);
        std::printf("%ux%u %s %s %zu %llu\n", im.width(), im.height(), im.encoding().c_str(),
                    im.header().frame_id().c_str(), d.size(), sum);
        std::fflush(stdout);
        got++;
      } else {
        sleep_ms(5);
      }
    }
  } else {
    std::fprintf(stderr, "unknown mode %s\n", mode.c_str());
    return 2;
  }
  pp->delete_contained_entities();
  factory->delete_participant(pp);
  return 0;
}
