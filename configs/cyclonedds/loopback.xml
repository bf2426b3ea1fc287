<?xml version="1.0" encoding="UTF-8"?>
<!-- mapalign on one machine (tests, `mapalign launch`): loopback only, unicast discovery.
     Use: export CYCLONEDDS_URI=file://$PWD/configs/cyclonedds/loopback.xml -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <!-- Maps and arrangements are MBs: large datagrams and fragments avoid retransmits. -->
      <MaxMessageSize>65500B</MaxMessageSize>
      <FragmentSize>64000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- The default (9) allows only 9 processes per host and domain. -->
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
    </Discovery>
    <Internal>
      <!-- max only: a min above net.core.rmem_max would make participant creation fail. -->
      <SocketReceiveBufferSize max="8MB"/>
      <!-- WhcHighInit too: Cyclone starts a writer's limit of unacknowledged bytes at 30 kB and
           adapts it; a reader that died without a goodbye acknowledges nothing until its lease
           ends (10 s), so a writer past 30 kB blocked that long (a coordinator killed early in a
           job stalled the hypothesizer's next withdrawal: jobs 9 s late). -->
      <Watermarks><WhcHigh>8MB</WhcHigh><WhcHighInit>8MB</WhcHighInit></Watermarks>
      <!-- Samples whose serialized (CDR) size is beyond this are dropped with a warning as soon
           as their first fragment arrives, before reassembly or deserialization (issue 11): a
           rogue writer cannot make a node allocate GBs. Well above the largest real sample
           (a 50 M pixel map is 50 MB); Cyclone's default is 2 GiB. -->
      <MaxSampleSize>256MiB</MaxSampleSize>
    </Internal>
  </Domain>
</CycloneDDS>
